if(TARGET kart_sim AND TARGET kart_drive AND TARGET kart_lidar)
  set(kart_participant_sources ${kart_participant_sources} ${CMAKE_CURRENT_SOURCE_DIR}/sim.cpp
      ${CMAKE_CURRENT_SOURCE_DIR}/sim_session.cpp PARENT_SCOPE)
  set(kart_participant_libs ${kart_participant_libs} kart_sim kart_drive kart_can kart_lidar PARENT_SCOPE)
  set(kart_participant_commands ${kart_participant_commands} sim PARENT_SCOPE)
endif()
