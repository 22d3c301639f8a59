cmake_minimum_required(VERSION 3.25)
# C is enabled because PCL's VTK dependency references MPI::MPI_C in its package config.
project(kart VERSION 0.1.0 DESCRIPTION "ROS-free autonomous kart stack on Fast DDS" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(KART_BUILD_TESTS "Build the tests" ON)
option(KART_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(KART_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(KartWarnings)

# Where the shared reference data lives (captures, tracks); tests also honour KART_DATA_DIR at run time.
set(KART_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Shared reference data")
get_filename_component(KART_DATA_DIR "${KART_DATA_DIR}" ABSOLUTE)

# --- Dependencies, all from Debian packages -------------------------------------------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
# Only the PCL components used: asking for all of PCL drags in VTK and its MPI references.
find_package(PCL 1.12 REQUIRED COMPONENTS common sample_consensus segmentation io)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs highgui)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)

if(KART_BUILD_FUZZERS)
  # Instrument everything for coverage and sanitizers; the fuzz targets add -fsanitize=fuzzer at link.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- Core libraries (no DDS) ------------------------------------------------------------------------
set(KART_CORE_MODULES common lidar perception planning control can drive sim viz)
# KART_ONLY_MODULES (a list, e.g. "lidar;can") builds just those core modules with their unit tests,
# benchmarks and offline commands, and no DDS: for working on one module at a time.
set(KART_ONLY_MODULES "" CACHE STRING "Build only these core modules (empty: everything)")
set(KART_EXCLUDE_MODULES "" CACHE STRING "Leave these core modules out (and what needs them)")
set(KART_ENABLED_MODULES "")
# What a module links besides common: asked for alone, it brings these along (the driver's kart side encodes with
# kart_can and steers its stops with kart_control).
set(KART_MODULE_DEPS_drive can control)
set(kart_only_modules ${KART_ONLY_MODULES})
foreach(module IN LISTS KART_ONLY_MODULES)
  list(APPEND kart_only_modules ${KART_MODULE_DEPS_${module}})
endforeach()
foreach(module IN LISTS KART_CORE_MODULES)
  if(kart_only_modules AND NOT module STREQUAL "common" AND NOT module IN_LIST kart_only_modules)
    continue()
  endif()
  if(module IN_LIST KART_EXCLUDE_MODULES)
    continue()
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/${module}/CMakeLists.txt)
    add_subdirectory(src/${module})
    list(APPEND KART_ENABLED_MODULES ${module})
  endif()
endforeach()

# --- Generated DDS types and the participants ----------------------------------------------------
if(NOT KART_ONLY_MODULES)
  include(KartIdl)
  add_subdirectory(idl)
  add_subdirectory(src/participants)
endif()
add_subdirectory(src/cli)

# The build enforces the split: no core library may link Fast DDS.
foreach(module IN LISTS KART_CORE_MODULES)
  if(TARGET kart_${module})
    kart_assert_no_dds(kart_${module})
  endif()
endforeach()

# --- Tests, benchmarks, fuzzers --------------------------------------------------------------------
if(KART_BUILD_TESTS)
  enable_testing()
  include(KartTesting)
  add_subdirectory(tests)
endif()
if(KART_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
    add_subdirectory(bench)
  endif()
endif()
if(KART_BUILD_FUZZERS AND EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
