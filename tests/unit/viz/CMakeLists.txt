kart_add_gtest(NAME test_viz_render SOURCES test_render.cpp LIBS kart_viz LABELS unit)
