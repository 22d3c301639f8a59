kart_add_gtest(NAME can_unit_tests
  SOURCES test_dbc.cpp test_kart_codec.cpp test_vesc.cpp test_bus.cpp test_watchdog.cpp
  LIBS kart_can
  LABELS unit
  TIMEOUT 60)
