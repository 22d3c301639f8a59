kart_add_gtest(NAME lidar_unit_tests
  SOURCES test_vlp16_decoder.cpp test_revolution.cpp test_sources.cpp test_decode_cli.cpp
  LIBS kart_lidar
  LABELS unit
  TIMEOUT 180)
# The CLI cases run the kart program: build it first.
add_dependencies(lidar_unit_tests kart)
