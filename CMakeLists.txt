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
  src/util/error.cpp
  src/util/atomic_file.cpp
  src/util/svg.cpp
  src/util/options.cpp
  src/history/history.cpp
  src/history/history_csv.cpp
  src/history/history_npy.cpp
  src/history/history_prefetch.cpp
  src/history/import.cpp
  src/worlds/world.cpp
  src/worlds/critter_world.cpp
  src/worlds/eye_world.cpp
  src/worlds/laser_world.cpp
  src/worlds/simulate.cpp
  src/structure/sense_statistics.cpp
  src/structure/pair_sums.cpp
  src/structure/metric.cpp
  src/structure/grouping.cpp
  src/structure/formation.cpp
  src/structure/top_eigen.cpp
  src/actions/motion.cpp
  src/actions/amvf.cpp
  src/actions/action_space.cpp
  src/actions/diagnosis.cpp
  src/learn/normalization.cpp
  src/learn/sources.cpp
  src/learn/learn.cpp
  src/learn/model_io.cpp
  src/report/scoring.cpp
  src/report/truth.cpp
  src/report/evaluation.cpp
  src/report/structure_figures.cpp
  src/report/action_figures.cpp
  src/report/report.cpp)
add_library(critter::critter ALIAS critter)
target_compile_features(critter PUBLIC cxx_std_20)
target_include_directories(critter
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(critter
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen ZLIB::ZLIB
          $<BUILD_INTERFACE:critter_warnings>)

add_executable(critter_cli apps/critter.cpp)
set_target_properties(critter_cli PROPERTIES OUTPUT_NAME critter)
target_link_libraries(critter_cli PRIVATE critter::critter nlohmann_json::nlohmann_json fmt::fmt
                                          CLI11::CLI11 critter_warnings)
target_include_directories(critter_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

include(GNUInstallDirs)
install(TARGETS critter critter_cli EXPORT critterTargets
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/critter DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT critterTargets NAMESPACE critter:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/critter)

# Code that the tests and benchmarks share: synthetic sensor arrays, naive references, and the
# library's internal headers (scoring, kernels) that they test directly.
if(CRITTER_BUILD_TESTS OR CRITTER_BUILD_BENCHMARKS)
  add_library(critter_testing STATIC testing/synthetic.cpp testing/reference.cpp)
  target_include_directories(critter_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(critter_testing PUBLIC critter::critter nlohmann_json::nlohmann_json
                                        PRIVATE critter_warnings)
endif()

if(CRITTER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CRITTER_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
