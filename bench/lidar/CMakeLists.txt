kart_add_benchmark(NAME bench_lidar SOURCES bench_decode.cpp LIBS kart_lidar)
