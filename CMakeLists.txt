cmake_minimum_required(VERSION 3.25)
project(critter VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Learning turn and travel actions with an uninterpreted sensorimotor apparatus")

# Tests and benchmarks are built only when critter is the top-level project.
set(CRITTER_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(CRITTER_BUILD_TESTS "Build the GoogleTest suite" ${CRITTER_TOP_LEVEL})
option(CRITTER_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${CRITTER_TOP_LEVEL})
option(CRITTER_BUILD_CLI "Build the critter command line" ${CRITTER_TOP_LEVEL})
option(CRITTER_SANITIZE "Build with AddressSanitizer and UBSan, stopping at the first report" OFF)
option(CRITTER_FUZZ "Build the libFuzzer targets of fuzz/ (clang; with CRITTER_SANITIZE)" OFF)
set(CRITTER_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Where the tests find the real robot logs (data/) and the paper; tests skip when absent")

# A top-level build defaults to Release; as a subproject the parent decides.
if(CRITTER_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
if(CRITTER_BUILD_CLI)
  find_package(CLI11 REQUIRED)
endif()

# MPI for `mpirun -n K critter learn` (docs/commands.md), by default whenever it is found. Only
# the command line links it; the library and the Python module do not.
find_package(MPI COMPONENTS CXX QUIET)
option(CRITTER_MPI "Let critter learn share its work among the ranks of mpirun (needs MPI)"
       ${MPI_CXX_FOUND})

# The Python module, by default whenever pybind11 is found. Debian's interpreter, whose numpy
# the module uses, goes before one that comes first on PATH (a pyenv shim).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
set(CRITTER_PYTHON_DEFAULT OFF)
if(Python3_FOUND AND pybind11_FOUND)
  set(CRITTER_PYTHON_DEFAULT ON)
endif()
option(CRITTER_BUILD_PYTHON "Build the Python module (needs pybind11 and Python 3)"
       ${CRITTER_PYTHON_DEFAULT})

# Warnings and sanitizers apply to critter's own targets only, never to its consumers.
add_library(critter_warnings INTERFACE)
target_compile_options(critter_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough)
# Never contract a * b + c into one FMA: models and histories must have the same bits on every
# machine (src/util/math.hpp), and an FMA rounds once where the source rounds twice.
target_compile_options(critter_warnings INTERFACE -ffp-contract=off)
# std::sqrt need not set errno (nothing reads it): the compiler then uses the processor's square
# root alone, which IEEE rounds exactly, and can run loops that take roots on vector lanes.
target_compile_options(critter_warnings INTERFACE -fno-math-errno)
# Floating-point operations are taken not to trap (critter never enables traps): a select such as
# `d > 0 ? a / d : 0` may then compute both sides on vector lanes. No value changes.
target_compile_options(critter_warnings INTERFACE -fno-trapping-math)
if(CRITTER_SANITIZE)
  target_compile_options(critter_warnings INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(critter_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(CRITTER_FUZZ)
  target_compile_options(critter_warnings INTERFACE -fsanitize=fuzzer-no-link)
endif()

add_library(critter
  src/util/error.cpp
  src/util/atomic_file.cpp
  src/util/cleanup.cpp
  src/util/svg.cpp
  src/util/options.cpp
  src/util/huge_pages.cpp
  src/util/cpu.cpp
  src/history/history.cpp
  src/history/history_csv.cpp
  src/history/plain_row.cpp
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
  src/learn/team.cpp
  src/learn/learn.cpp
  src/learn/ceilings.cpp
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
# The header-only dependencies are needed to build critter, not to use it: its public headers
# include neither. fmt, zlib and threads are linked into consumers of the static library.
target_link_libraries(critter
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:Eigen3::Eigen>
          fmt::fmt ZLIB::ZLIB Threads::Threads $<BUILD_INTERFACE:critter_warnings>)
# The Python module links the static library into a shared object.
set_target_properties(critter PROPERTIES POSITION_INDEPENDENT_CODE ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS critter EXPORT critterTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/critter DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT critterTargets NAMESPACE critter:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/critter)
configure_package_config_file(cmake/critterConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/critterConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/critter)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/critterConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/critterConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/critterConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/critter)

# The command line: installed, not exported with the library.
if(CRITTER_BUILD_CLI)
  add_executable(critter_cli apps/critter.cpp)
  set_target_properties(critter_cli PROPERTIES OUTPUT_NAME critter)
  target_link_libraries(critter_cli PRIVATE critter::critter nlohmann_json::nlohmann_json fmt::fmt
                                            CLI11::CLI11 critter_warnings)
  if(CRITTER_MPI)
    # MPI in a module of its own (apps/mpi_module.hpp), which the command line loads only under
    # mpirun: a command run alone loads none of MPI's libraries. Beside the executable in the
    # build folder, in <libdir>/critter when installed.
    find_package(MPI REQUIRED COMPONENTS CXX)
    add_library(critter_mpi MODULE apps/mpi_module.cpp)
    set_target_properties(critter_mpi PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                                                 CXX_VISIBILITY_PRESET hidden)
    target_link_libraries(critter_mpi PRIVATE MPI::MPI_CXX critter_warnings)
    target_compile_features(critter_mpi PRIVATE cxx_std_20)
    # Only MPI's C functions are called: without the C++ bindings' header, and with libraries
    # linked as needed, Open MPI's libmpi_cxx is not loaded.
    target_compile_definitions(critter_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
    target_link_options(critter_mpi PRIVATE -Wl,--as-needed)
    install(TARGETS critter_mpi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/critter)
    file(RELATIVE_PATH critter_mpi_dir ${CMAKE_INSTALL_FULL_BINDIR}
         ${CMAKE_INSTALL_FULL_LIBDIR}/critter)
    target_sources(critter_cli PRIVATE apps/mpi_team.cpp)
    target_compile_definitions(critter_cli PRIVATE CRITTER_MPI_MODULE_DIR="${critter_mpi_dir}")
    target_link_libraries(critter_cli PRIVATE ${CMAKE_DL_LIBS})
    add_dependencies(critter_cli critter_mpi)
  else()
    target_sources(critter_cli PRIVATE apps/no_team.cpp)
  endif()
  target_include_directories(critter_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  install(TARGETS critter_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# Code that the tests and benchmarks share: synthetic sensor arrays, naive references, and the
# library's internal headers (scoring, kernels) that they test directly.
if(CRITTER_BUILD_TESTS OR CRITTER_BUILD_BENCHMARKS)
  add_library(critter_testing STATIC testing/synthetic.cpp testing/reference.cpp)
  target_include_directories(critter_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(critter_testing PUBLIC critter::critter nlohmann_json::nlohmann_json
                                        PRIVATE critter_warnings)
endif()

if(CRITTER_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(CRITTER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CRITTER_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CRITTER_FUZZ)
  add_subdirectory(fuzz)
endif()
