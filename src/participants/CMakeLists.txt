# The DDS side: the participant framework, conversions between IDL and core types, and the participants.
# Everything here is linked into the `kart` program as object code. Neither the framework nor the participants know
# the command line: each participant exports its Options and run(options, stop), and its flags are src/cli's
# (src/cli/participants/cmd_<name>.cpp, with the DDS flags and the process's stop in kart_dds_cli).
add_library(kart_dds STATIC framework/participant.cpp framework/stop.cpp framework/convert.cpp)
target_include_directories(kart_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kart_dds PUBLIC kart_dds_types kart_common PRIVATE kart_warnings)
add_library(kart_dds_cli STATIC ${CMAKE_SOURCE_DIR}/src/cli/dds_options.cpp
                                ${CMAKE_SOURCE_DIR}/src/cli/participant_command.cpp)
target_include_directories(kart_dds_cli PUBLIC ${CMAKE_SOURCE_DIR}/src/cli)
target_link_libraries(kart_dds_cli PUBLIC kart_dds CLI11::CLI11 PRIVATE kart_warnings)

set(kart_participant_sources tools/topic.cpp tools/request.cpp)
set(kart_participant_libs kart_dds)
# The participants built, by command name: src/cli adds the command file of each.
set(kart_participant_commands topic request)
foreach(p driver perception planner sim up view)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${p}/CMakeLists.txt)
    add_subdirectory(${p})
  endif()
endforeach()
add_library(kart_participants OBJECT ${kart_participant_sources})
target_link_libraries(kart_participants PUBLIC ${kart_participant_libs} PRIVATE kart_warnings nlohmann_json::nlohmann_json)
set(kart_participant_commands ${kart_participant_commands} PARENT_SCOPE)
