# Participants on two network namespaces joined by a veth pair (label netns; needs root and iproute2, and
# fastdds-tools for the discovery server case: a test without them skips and says why). Added by
# tests/system/CMakeLists.txt with add_subdirectory(netns).
kart_add_gtest(NAME test_netns SOURCES test_netns.cpp LIBS kart_test_support LABELS "system;netns" TIMEOUT 900)
# The single-host baseline lap sends UDP on the host's loopback: not at the same time as the test that measures it.
# It drives in real time too: not beside the container image's compile (realtime_quiet).
set_tests_properties(test_netns PROPERTIES RESOURCE_LOCK "loopback_traffic;realtime_quiet")
