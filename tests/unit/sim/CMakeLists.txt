# One test program per test_*.cpp file in this folder.
file(GLOB kart_sim_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(f IN LISTS kart_sim_test_files)
  get_filename_component(base ${f} NAME_WE)
  set(libs kart_sim nlohmann_json::nlohmann_json PkgConfig::PCAP)
  # The system tests' report readers, checked on what the report writer makes.
  if(base STREQUAL "test_report_reader")
    list(APPEND libs kart_test_support)
  endif()
  kart_add_gtest(NAME sim_${base} SOURCES ${f} LIBS ${libs} LABELS unit)
endforeach()
