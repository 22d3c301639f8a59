kart_add_gtest(NAME can_unit_tests
  SOURCES test_dbc.cpp test_kart_codec.cpp test_vesc.cpp test_bus.cpp
  LIBS kart_can
  LABELS unit
  TIMEOUT 60)
# The SocketCAN backend on this host's kernel (skips without AF_CAN: tests/allowed-skips.txt).
kart_add_gtest(NAME can_socketcan_host SOURCES test_socketcan_host.cpp LIBS kart_can LABELS unit TIMEOUT 30)
