# The SocketCAN system test in a VM (label vm). Added by tests/system/CMakeLists.txt with add_subdirectory(vm).
if(TARGET kart-can-probe AND TARGET kart-driver)
  add_test(NAME vm_socketcan
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_vm_test.sh $<TARGET_FILE:kart-can-probe>
            ${CMAKE_SOURCE_DIR}/profiles/can/kart.dbc ${CMAKE_CURRENT_BINARY_DIR}/vm-work $<TARGET_FILE:kart-driver>
            ${CMAKE_SOURCE_DIR}/profiles)
  # Its watchdog check times 150 ms (within 20 ms) inside an emulated VM: it runs alone (RUN_SERIAL, about 15 s).
  # Beside test_generalisation it once took 175 ms in CI.
  set_tests_properties(vm_socketcan PROPERTIES LABELS "system;vm" SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
