set(kart_participant_sources ${kart_participant_sources}
    ${CMAKE_CURRENT_SOURCE_DIR}/up.cpp ${CMAKE_CURRENT_SOURCE_DIR}/supervisor.cpp PARENT_SCOPE)
set(kart_participant_commands ${kart_participant_commands} up PARENT_SCOPE)
