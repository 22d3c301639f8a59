# Core planning library: the expansion planner, dead-end safety and the per-grid Planner. It uses kart_control
# (pure pursuit, speed policy); kart_control never uses kart_planning. No DDS, no OpenCV.
add_library(kart_planning STATIC confirmed_corridor.cpp expansion_planner.cpp footprint_guard.cpp planner.cpp
                                 planner_params.cpp)
target_link_libraries(kart_planning PUBLIC kart_common kart_control PRIVATE kart_warnings)

# `kart plan` (src/cli/cmd_planning_plan.cpp) reads and draws PNGs with OpenCV. The CLI links kart_planning only,
# so the OpenCV link is attached to the `kart` program itself once the top directory has defined it; the core
# library above stays free of OpenCV.
function(kart_planning_link_cli_opencv)
  if(TARGET kart AND EXISTS ${CMAKE_SOURCE_DIR}/src/cli/cmd_planning_plan.cpp)
    target_link_libraries(kart PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL kart_planning_link_cli_opencv)
