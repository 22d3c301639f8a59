kart_add_benchmark(NAME bench_sim SOURCES bench_sim.cpp LIBS kart_sim)
