cmake_minimum_required(VERSION 3.25)
project(critter VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Learning turn and travel actions with an uninterpreted sensorimotor apparatus")

# Tests and benchmarks are built only when critter is the top-level project.
set(CRITTER_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(CRITTER_BUILD_TESTS "Build the GoogleTest suite" ${CRITTER_TOP_LEVEL})
option(CRITTER_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${CRITTER_TOP_LEVEL})
option(CRITTER_SANITIZE "Build with AddressSanitizer and UBSan, stopping at the first report" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

# Warnings and sanitizers apply to critter's own targets only, never to its consumers.
add_library(critter_warnings INTERFACE)
target_compile_options(critter_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough)
if(CRITTER_SANITIZE)
  target_compile_options(critter_warnings INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(critter_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_library(critter
  src/error.cpp
  src/atomic_file.cpp
  src/history.cpp
  src/history_csv.cpp
  src/history_npy.cpp
  src/history_prefetch.cpp
  src/svg.cpp
  src/world.cpp
  src/critter_world.cpp
  src/eye_world.cpp
  src/laser_world.cpp
  src/simulate.cpp
  src/sense_statistics.cpp
  src/pair_sums.cpp
  src/metric.cpp
  src/grouping.cpp
  src/formation.cpp
  src/top_eigen.cpp
  src/synthetic.cpp
  src/scoring.cpp
  src/learn.cpp
  src/motion.cpp
  src/amvf.cpp
  src/action_space.cpp
  src/action_figures.cpp
  src/diagnosis.cpp
  src/report.cpp
  src/import.cpp)
add_library(critter::critter ALIAS critter)
target_compile_features(critter PUBLIC cxx_std_20)
target_include_directories(critter PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(critter
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt Eigen3::Eigen ZLIB::ZLIB $<BUILD_INTERFACE:critter_warnings>)

add_executable(critter_cli apps/critter.cpp)
set_target_properties(critter_cli PROPERTIES OUTPUT_NAME critter)
target_link_libraries(critter_cli PRIVATE critter::critter fmt::fmt CLI11::CLI11 critter_warnings)

include(GNUInstallDirs)
install(TARGETS critter critter_cli EXPORT critterTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/critter DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT critterTargets NAMESPACE critter:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/critter)

if(CRITTER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CRITTER_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
