# VLP-16 decoding, revolution assembly and packet sources (UDP, pcap, raw files). No DDS.
add_library(kart_lidar STATIC
  vlp16_packet.cpp
  vlp16_decoder.cpp
  revolution.cpp
  params.cpp
  sources.cpp)
target_link_libraries(kart_lidar PUBLIC kart_common PRIVATE PkgConfig::PCAP kart_warnings)
