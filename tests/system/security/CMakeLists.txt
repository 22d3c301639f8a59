# DDS Security: the secure profile with certificates and signed permissions from scripts/make-security (openssl),
# secure participants as processes, a driver whose CAN frames the test receives. Domains 70-74.
kart_add_gtest(NAME test_security SOURCES test_security.cpp LIBS kart_test_support kart_can kart_common
               LABELS "security" TIMEOUT 600)
# UDP traffic on loopback: not at the same time as the test that measures loopback bytes.
# It drives in real time too: not beside the container image's compile (realtime_quiet).
set_tests_properties(test_security PROPERTIES RESOURCE_LOCK "loopback_traffic;realtime_quiet")
