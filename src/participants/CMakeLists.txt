# The DDS side: the participant framework, conversions between IDL and core types, and the participants.
# Everything here is linked into the `kart` program as object code (commands register themselves statically).
# The framework knows no command line; the DDS flags that fill its options are src/cli's (kart_dds_cli).
add_library(kart_dds STATIC framework/participant.cpp framework/shutdown.cpp framework/stop.cpp framework/convert.cpp)
target_include_directories(kart_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kart_dds PUBLIC kart_dds_types kart_common PRIVATE kart_warnings)
add_library(kart_dds_cli STATIC ${CMAKE_SOURCE_DIR}/src/cli/dds_options.cpp
                                ${CMAKE_SOURCE_DIR}/src/cli/participant_command.cpp)
target_include_directories(kart_dds_cli PUBLIC ${CMAKE_SOURCE_DIR}/src/cli)
target_link_libraries(kart_dds_cli PUBLIC kart_dds CLI11::CLI11 PRIVATE kart_warnings)

set(kart_participant_sources tools/topic_cmd.cpp tools/request_cmd.cpp)
set(kart_participant_libs kart_dds kart_dds_cli)
foreach(p driver perception planner sim up view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${p}/CMakeLists.txt)
    add_subdirectory(${p})
  endif()
endforeach()
add_library(kart_participants OBJECT ${kart_participant_sources})
target_link_libraries(kart_participants PUBLIC ${kart_participant_libs} PRIVATE kart_warnings nlohmann_json::nlohmann_json)
