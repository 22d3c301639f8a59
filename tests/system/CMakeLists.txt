# System tests: the whole stack as separate processes (kart up --sim), the SocketCAN backend in a VM, the
# participants in containers.
kart_add_gtest(NAME test_laps SOURCES test_laps.cpp LIBS kart_test_support LABELS "system" TIMEOUT 1200)
# UDP traffic on loopback: not at the same time as the test that measures loopback bytes.
# It drives in real time too: not beside the container image's compile (realtime_quiet).
set_tests_properties(test_laps PROPERTIES RESOURCE_LOCK "loopback_traffic;realtime_quiet")
kart_add_gtest(NAME test_generalisation SOURCES test_generalisation.cpp LIBS kart_test_support LABELS "system" TIMEOUT 2400)
set_tests_properties(test_generalisation PROPERTIES RESOURCE_LOCK loopback_traffic)
# A subset of scripts/robustness's matrix on the built-in track (lockstep: not sensitive to load).
kart_add_gtest(NAME test_robustness SOURCES test_robustness.cpp LIBS kart_test_support LABELS "system" TIMEOUT 900)
set_tests_properties(test_robustness PROPERTIES RESOURCE_LOCK loopback_traffic)
# The simulator in lockstep against a stand-in stack that answers late (tags, not timing, pair answers).
kart_add_gtest(NAME test_lockstep SOURCES test_lockstep.cpp LIBS kart_test_support kart_can kart_lidar kart_common
               LABELS "system" TIMEOUT 300)
set_tests_properties(test_lockstep PROPERTIES RESOURCE_LOCK loopback_traffic)
add_subdirectory(vm)
add_subdirectory(netns)
add_subdirectory(security)
add_subdirectory(soak)
add_subdirectory(container)
add_subdirectory(faults)
add_subdirectory(view)
