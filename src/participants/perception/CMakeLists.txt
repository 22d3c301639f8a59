if(TARGET kart_perception)
  set(kart_participant_sources ${kart_participant_sources} ${CMAKE_CURRENT_SOURCE_DIR}/perception_cmd.cpp PARENT_SCOPE)
  set(kart_participant_libs ${kart_participant_libs} kart_perception PARENT_SCOPE)
endif()
