if(TARGET kart_planning)
  set(kart_participant_sources ${kart_participant_sources} ${CMAKE_CURRENT_SOURCE_DIR}/planner_cmd.cpp PARENT_SCOPE)
  set(kart_participant_libs ${kart_participant_libs} kart_planning PARENT_SCOPE)
endif()
