# DDS hop benchmarks: the payloads (a VLP-16 revolution, cost grids) and the raw floor's opaque type, a
# ping-pong between two processes (bench_dds_hop) and what a hop costs outside the transport (bench_dds_codec).
add_library(kart_bench_dds_payloads STATIC hop_payloads.cpp)
target_link_libraries(kart_bench_dds_payloads PUBLIC kart_dds kart_dds_types kart_common PRIVATE kart_perception_synthetic kart_warnings)

add_executable(bench_dds_hop dds_hop.cpp)
target_link_libraries(bench_dds_hop PRIVATE kart_bench_dds_payloads kart_dds kart_dds_cli kart_dds_types kart_warnings
                      nlohmann_json::nlohmann_json)

kart_add_benchmark(NAME bench_dds_codec SOURCES bench_dds_codec.cpp LIBS kart_bench_dds_payloads kart_dds kart_dds_types)
