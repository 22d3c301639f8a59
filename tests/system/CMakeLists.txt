# System tests: the whole stack as separate processes (kart up --sim), the SocketCAN backend in a VM.
kart_add_gtest(NAME test_laps SOURCES test_laps.cpp LIBS kart_test_support LABELS "system" TIMEOUT 1200)
# UDP traffic on loopback: not at the same time as the test that measures loopback bytes.
set_tests_properties(test_laps PROPERTIES RESOURCE_LOCK loopback_traffic)
add_subdirectory(vm)
