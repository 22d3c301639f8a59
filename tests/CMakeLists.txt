# Support code for tests that run programs as processes (integration and system tests).
add_library(kart_test_support STATIC support/process.cpp support/report.cpp)
# The main of every GoogleTest program (kart_add_gtest): a skipped case makes the program exit 77, which ctest
# shows as "Skipped"; under CI=true a skip not listed in tests/allowed-skips.txt fails.
add_library(kart_gtest_main STATIC support/gtest_main.cpp)
target_link_libraries(kart_gtest_main PUBLIC GTest::gtest)
target_compile_definitions(kart_gtest_main PRIVATE
  KART_ALLOWED_SKIPS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/allowed-skips.txt")
target_include_directories(kart_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(kart_test_support PRIVATE KART_DATA_DIR_DEFAULT="${KART_DATA_DIR}")
target_link_libraries(kart_test_support PUBLIC Threads::Threads nlohmann_json::nlohmann_json)

foreach(module IN LISTS KART_ENABLED_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/CMakeLists.txt)
    add_subdirectory(unit/${module})
  endif()
endforeach()
if(NOT KART_ONLY_MODULES)
  foreach(dir integration system)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endif()

# The layout's rules, file by file: no core file includes DDS or the command line, no participant the command line.
add_test(NAME layout_rules COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout_rules.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(layout_rules PROPERTIES LABELS "unit")

# The `fuzz` label: libFuzzer targets built with clang in their own folder, each run briefly.
add_test(NAME fuzz_smoke COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzz.sh ${CMAKE_SOURCE_DIR}
         ${CMAKE_BINARY_DIR}/fuzz 20)
set_tests_properties(fuzz_smoke PROPERTIES LABELS "fuzz" SKIP_RETURN_CODE 77 TIMEOUT 1500
                     ENVIRONMENT "KART_DATA_DIR=${KART_DATA_DIR}")

# Unit tests that send UDP on loopback stay clear of the one that measures loopback bytes.
foreach(t lidar_unit_tests can_unit_tests)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES RESOURCE_LOCK loopback_traffic)
  endif()
endforeach()
