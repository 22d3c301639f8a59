# The DDS side: the participant framework, conversions between IDL and core types, and the participants.
# Everything here is linked into the `kart` program as object code (commands register themselves statically).
add_library(kart_dds STATIC framework/participant.cpp framework/shutdown.cpp framework/convert.cpp)
target_include_directories(kart_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/src/cli)
target_link_libraries(kart_dds PUBLIC kart_dds_types kart_common CLI11::CLI11 PRIVATE kart_warnings)

set(kart_participant_sources tools/topic_cmd.cpp tools/request_cmd.cpp)
set(kart_participant_libs kart_dds)
foreach(p driver perception planner sim up view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${p}/CMakeLists.txt)
    add_subdirectory(${p})
  endif()
endforeach()
add_library(kart_participants OBJECT ${kart_participant_sources})
target_link_libraries(kart_participants PUBLIC ${kart_participant_libs} PRIVATE kart_warnings)
