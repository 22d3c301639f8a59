set(kart_participant_sources ${kart_participant_sources}
    ${CMAKE_CURRENT_SOURCE_DIR}/up_cmd.cpp ${CMAKE_CURRENT_SOURCE_DIR}/supervisor.cpp PARENT_SCOPE)
