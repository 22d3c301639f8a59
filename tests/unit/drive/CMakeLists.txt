kart_add_gtest(NAME drive_unit_tests
  SOURCES test_watchdog.cpp test_supervisor.cpp
  LIBS kart_drive
  LABELS unit
  TIMEOUT 60)
