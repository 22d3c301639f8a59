# Perception core: ground removal, occupancy grid, cost blur. PCL stays in ground_pcl.cpp and cloud_io.cpp,
# OpenCV in cost_blur.cpp and costmap_image.cpp.
add_library(kart_perception STATIC
  params.cpp
  pipeline.cpp
  ground_fast.cpp
  ground_pcl.cpp
  cost_blur.cpp
  cloud_io.cpp
  costmap_image.cpp
  ground_local.cpp
  mount.cpp)
target_link_libraries(kart_perception
  PUBLIC kart_common
  PRIVATE pcl_common pcl_sample_consensus pcl_segmentation pcl_io opencv_core opencv_imgproc opencv_imgcodecs
          kart_warnings)

# `kart perceive` reads VLP-16 captures through the lidar module when it is part of the build (the kart program
# links kart_lidar then, through cmd_lidar_decode.cpp). The definition applies to the kart program only.
if(TARGET kart_lidar)
  target_compile_definitions(kart_perception INTERFACE $<$<STREQUAL:$<TARGET_PROPERTY:NAME>,kart>:KART_HAVE_LIDAR=1>)
endif()
