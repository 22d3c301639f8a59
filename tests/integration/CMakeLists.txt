# Integration tests: real `kart` processes talking DDS on this host (single-host or UDP-loopback profiles only).
kart_add_gtest(NAME test_dds_exchange SOURCES test_dds_exchange.cpp LIBS kart_test_support
               LABELS "integration" TIMEOUT 300)
set_tests_properties(test_dds_exchange PROPERTIES RESOURCE_LOCK dds_domain)
kart_add_gtest(NAME test_cli_errors SOURCES test_cli_errors.cpp LIBS kart_test_support kart_common
               LABELS "integration;unit" TIMEOUT 120)
