kart_add_benchmark(NAME bench_planning SOURCES bench_planner.cpp LIBS kart_planning)
