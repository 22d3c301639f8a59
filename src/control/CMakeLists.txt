# Core control library: pure pursuit, the speed policy and the steering along the last path in a stop. No DDS, no OpenCV.
add_library(kart_control STATIC pure_pursuit.cpp speed_policy.cpp stop_path.cpp)
target_link_libraries(kart_control PUBLIC kart_common PRIVATE kart_warnings)
