kart_add_benchmark(NAME bench_can SOURCES bench_can.cpp LIBS kart_can kart_drive)
