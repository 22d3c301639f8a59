# The `kart` program. Command files are named cmd_<module>_<name>.cpp and are built when their core module
# is; the participants' commands are participants/cmd_<name>.cpp, one for each participant src/participants built.
set(kart_cli_sources main.cpp)
# The participants' commands first: `kart --help` lists the commands in the order they register.
if(TARGET kart_participants)
  foreach(p IN LISTS kart_participant_commands)
    list(APPEND kart_cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/participants/cmd_${p}.cpp)
  endforeach()
endif()
file(GLOB cmd_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
# cmd_common_*.cpp files need only kart_common.
set(kart_cli_libs kart_common CLI11::CLI11)
foreach(f IN LISTS cmd_files)
  get_filename_component(base ${f} NAME_WE)
  string(REGEX REPLACE "^cmd_([a-z]+)_.*$" "\\1" module ${base})
  if(module IN_LIST KART_ENABLED_MODULES)
    list(APPEND kart_cli_sources ${f})
    list(APPEND kart_cli_libs kart_${module})
  endif()
endforeach()
add_executable(kart ${kart_cli_sources})
target_include_directories(kart PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
list(REMOVE_DUPLICATES kart_cli_libs)
target_link_libraries(kart PRIVATE ${kart_cli_libs} kart_warnings nlohmann_json::nlohmann_json)
if(TARGET kart_participants)
  target_link_libraries(kart PRIVATE kart_participants kart_dds_cli)
endif()

# `kart-driver`: the program for the kart's own computer: the driver participant and the operator's DDS tools
# (`topic`, `request`), without perception, planning, the simulator or the viewer, so without PCL and OpenCV.
# It is what the SocketCAN VM test runs on a real bus (tests/system/vm).
if(TARGET kart_drive AND TARGET kart_lidar AND TARGET kart_dds)
  add_executable(kart-driver main.cpp participants/cmd_driver.cpp participants/cmd_topic.cpp
                             participants/cmd_request.cpp ${CMAKE_SOURCE_DIR}/src/participants/driver/driver.cpp
                             ${CMAKE_SOURCE_DIR}/src/participants/tools/topic.cpp
                             ${CMAKE_SOURCE_DIR}/src/participants/tools/request.cpp)
  target_include_directories(kart-driver PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(kart-driver PRIVATE kart_dds kart_dds_cli kart_lidar kart_drive kart_can kart_common
                                            CLI11::CLI11 kart_warnings)
endif()
