# One test program per test_*.cpp file in this folder.
file(GLOB kart_sim_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(f IN LISTS kart_sim_test_files)
  get_filename_component(base ${f} NAME_WE)
  kart_add_gtest(NAME sim_${base} SOURCES ${f} LIBS kart_sim nlohmann_json::nlohmann_json LABELS unit)
endforeach()
