kart_add_gtest(NAME test_control SOURCES test_control.cpp LIBS kart_control LABELS unit)
kart_add_gtest(NAME test_stop_path SOURCES test_stop_path.cpp LIBS kart_control kart_sim LABELS unit)
