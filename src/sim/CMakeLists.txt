# kart_sim: the simulator core (tracks, evaluation, kart model, LiDAR ray-caster). Every .cpp in this folder
# is part of the library, so new files join without editing this list.
file(GLOB kart_sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(kart_sim STATIC ${kart_sim_sources})
target_link_libraries(kart_sim
  PUBLIC kart_common
  PRIVATE kart_warnings opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json PkgConfig::PCAP)
target_include_directories(kart_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The LiDAR ray-caster encodes its returns with the shared VLP-16 packet encoder.
if(TARGET kart_lidar)
  target_link_libraries(kart_sim PUBLIC kart_lidar)
endif()
