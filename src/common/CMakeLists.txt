add_library(kart_common STATIC log.cpp check.cpp config.cpp vehicle.cpp method.cpp)
target_include_directories(kart_common PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_link_libraries(kart_common PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads PRIVATE kart_warnings)
