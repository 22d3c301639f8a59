if(TARGET kart_lidar AND TARGET kart_drive)
  set(kart_participant_sources ${kart_participant_sources} ${CMAKE_CURRENT_SOURCE_DIR}/driver_cmd.cpp PARENT_SCOPE)
  set(kart_participant_libs ${kart_participant_libs} kart_lidar kart_drive kart_can PARENT_SCOPE)
endif()
