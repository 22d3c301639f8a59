kart_add_gtest(NAME test_control SOURCES test_control.cpp LIBS kart_control LABELS unit)
