add_library(kart_perception_synthetic STATIC synthetic_scene.cpp)
target_link_libraries(kart_perception_synthetic PUBLIC kart_common PRIVATE kart_warnings)
target_include_directories(kart_perception_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

kart_add_gtest(NAME test_perception_pipeline SOURCES test_pipeline.cpp
  LIBS kart_perception kart_perception_synthetic LABELS unit TIMEOUT 300)
kart_add_gtest(NAME test_perception_params_io SOURCES test_params_io.cpp LIBS kart_perception LABELS unit)

# The real captures go through the VLP-16 decoder: only when the lidar module is part of the build.
if(TARGET kart_lidar)
  kart_add_gtest(NAME test_perception_real_capture SOURCES test_real_capture.cpp
    LIBS kart_perception kart_lidar LABELS unit)
endif()

# The mount from the ground, on the simulator's revolutions (decoded by the lidar module).
if(TARGET kart_lidar AND TARGET kart_sim)
  kart_add_gtest(NAME test_perception_mount SOURCES test_mount.cpp LIBS kart_perception kart_sim kart_lidar LABELS unit)
endif()
