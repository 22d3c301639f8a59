# libFuzzer targets: configure a separate build with clang, e.g.
#   cmake -S . -B build/fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DKART_BUILD_FUZZERS=ON \
#         -DKART_BUILD_TESTS=OFF -DKART_BUILD_BENCHMARKS=OFF
# (with -DKART_ONLY_MODULES="lidar;can;sim" the configure is quicker, but the conversions' target is left out).
# kart_add_fuzzer(NAME name SOURCES ... LIBS ...) builds build/fuzz/bin/<name> with ASan and UBSan.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "KART_BUILD_FUZZERS needs clang (libFuzzer)")
endif()
set(KART_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
function(kart_add_fuzzer)
  cmake_parse_arguments(F "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${F_NAME} ${F_SOURCES})
  target_compile_options(${F_NAME} PRIVATE ${KART_FUZZ_FLAGS})
  target_link_options(${F_NAME} PRIVATE ${KART_FUZZ_FLAGS})
  target_link_libraries(${F_NAME} PRIVATE ${F_LIBS})
endfunction()
foreach(module IN LISTS KART_ENABLED_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
# The message conversions: the participants' framework is configured unless KART_ONLY_MODULES is set.
if(TARGET kart_dds)
  add_subdirectory(dds)
endif()
