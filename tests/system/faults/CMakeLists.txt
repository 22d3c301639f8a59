# Fault injection on a simulated lap in real time (label fault): participants killed, frozen and restarted, the
# LiDAR silenced, stale and garbled commands, clouds and packets. KART_FAULT_REPEATS (default 3) sets how many times
# each fault is repeated; the documented run uses 10 (README, reliability).
kart_add_gtest(NAME test_faults SOURCES test_faults.cpp LIBS kart_test_support LABELS "system;fault" TIMEOUT 900)
# Real time with watchdog bounds of a tenth of a second: it runs alone (RUN_SERIAL), as the stack runs alone on the
# kart's computer; a parallel build or test on the same two cores would be load the kart never sees.
set_tests_properties(test_faults PROPERTIES RUN_SERIAL TRUE)
