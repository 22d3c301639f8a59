kart_add_gtest(NAME test_expansion_planner SOURCES test_expansion_planner.cpp LIBS kart_planning LABELS unit)
kart_add_gtest(NAME test_planner SOURCES test_planner.cpp LIBS kart_planning LABELS unit)
kart_add_gtest(NAME test_plan_command SOURCES test_plan_command.cpp LIBS kart_planning nlohmann_json::nlohmann_json
               LABELS unit)
kart_add_gtest(NAME test_confirmed_corridor SOURCES test_confirmed_corridor.cpp LIBS kart_planning LABELS unit)
kart_add_gtest(NAME test_footprint_guard SOURCES test_footprint_guard.cpp LIBS kart_planning LABELS unit)
