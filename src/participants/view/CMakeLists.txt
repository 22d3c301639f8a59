if(TARGET kart_viz)
  set(kart_participant_sources ${kart_participant_sources} ${CMAKE_CURRENT_SOURCE_DIR}/view_cmd.cpp PARENT_SCOPE)
  set(kart_participant_libs ${kart_participant_libs} kart_viz opencv_highgui opencv_imgcodecs PARENT_SCOPE)
endif()
