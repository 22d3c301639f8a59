# kart_add_gtest(NAME name SOURCES ... LIBS ... LABELS ... [TIMEOUT s] [ENV VAR=VALUE ...])
# Builds one GoogleTest program into build/bin and registers it with ctest under the given labels.
find_package(GTest REQUIRED)
include(GoogleTest)

function(kart_add_gtest)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;ENV" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} kart_gtest_main GTest::gtest GTest::gmock kart_warnings)
  target_compile_definitions(${T_NAME} PRIVATE
    KART_DATA_DIR_DEFAULT="${KART_DATA_DIR}"
    KART_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    KART_BINARY_DIR="${CMAKE_BINARY_DIR}")
  # One ctest entry per program keeps the run short on two cores; the gtest output still names every case.
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} --gtest_color=no)
  # A skipped case exits 77 (tests/support/gtest_main.cpp): ctest shows the program as skipped, not passed.
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT} SKIP_RETURN_CODE 77
    ENVIRONMENT "KART_BIN=${CMAKE_BINARY_DIR}/bin/kart;KART_PROFILES=${CMAKE_SOURCE_DIR}/profiles;${T_ENV}")
endfunction()
