# Core control library: pure pursuit and the speed policy. No DDS, no OpenCV.
add_library(kart_control STATIC pure_pursuit.cpp speed_policy.cpp)
target_link_libraries(kart_control PUBLIC kart_common PRIVATE kart_warnings)
