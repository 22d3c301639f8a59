# Integration tests: real `kart` processes talking DDS on this host (single-host or UDP-loopback profiles only).
kart_add_gtest(NAME test_dds_exchange SOURCES test_dds_exchange.cpp LIBS kart_test_support
               LABELS "integration" TIMEOUT 300 ENV KART_DOMAIN_ID=11)
# It measures the bytes crossing loopback: nothing else may send UDP on loopback meanwhile.
set_tests_properties(test_dds_exchange PROPERTIES RESOURCE_LOCK loopback_traffic)
kart_add_gtest(NAME test_cli_errors SOURCES test_cli_errors.cpp LIBS kart_test_support kart_common
               LABELS "integration;unit" TIMEOUT 120 ENV KART_DOMAIN_ID=12)
# kart sim writes a recording in real time (LiDAR packets to a loopback port nobody reads), kart calibrate reads it.
kart_add_gtest(NAME test_calibrate SOURCES test_calibrate.cpp LIBS kart_test_support
               LABELS "integration" TIMEOUT 300 ENV KART_DOMAIN_ID=13)
# The participants' newest-sample mailbox (framework code, no processes).
kart_add_gtest(NAME test_mailbox SOURCES test_mailbox.cpp LIBS kart_dds LABELS "unit" TIMEOUT 60)
# The conversions between the core types and the messages (framework code, no processes); the command's test hands
# a non-finite command to the supervisor.
if(TARGET kart_drive)
  kart_add_gtest(NAME test_convert SOURCES test_convert.cpp LIBS kart_dds kart_drive LABELS "unit" TIMEOUT 60)
endif()
