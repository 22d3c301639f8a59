# kart_viz: draws the live view (cost grid, path, goal, kart, text panel) from core types into an OpenCV image.
# No DDS and no window here: `kart view` shows or writes what it returns.
add_library(kart_viz STATIC render.cpp)
target_link_libraries(kart_viz PUBLIC kart_common opencv_core PRIVATE opencv_imgproc kart_warnings)
target_include_directories(kart_viz SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
