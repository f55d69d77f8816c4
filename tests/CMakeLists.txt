find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per source module, named after it.
set(CRITTER_TESTS
  history_csv_test
  plain_row_test
  history_npy_test
  critter_world_test
  eye_world_test
  laser_world_test
  simulate_test
  sense_statistics_test
  normalization_test
  pair_sums_test
  top_eigen_test
  grouping_test
  formation_test
  learn_test
  motion_test
  amvf_test
  diagnosis_test
  report_test
  import_test
  options_test
  model_io_test
  golden_test
  math_test
  action_space_test
  episodes_test
  segments_test
  in_order_test
  cleanup_test
  cli_test)
foreach(name IN LISTS CRITTER_TESTS)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE critter_testing fmt::fmt GTest::gtest_main critter_warnings)
  target_compile_definitions(${name} PRIVATE
    CRITTER_EXE="$<TARGET_FILE:critter_cli>"
    CRITTER_SHARED_DIR="${CRITTER_SHARED_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()
add_dependencies(cli_test critter_cli)

# The golden models again with glibc's plain (non-FMA) exp, log, sin, cos, ... chosen by hand: a
# model must not depend on which variant the processor makes glibc pick (src/util/math.hpp).
add_test(NAME golden_without_fma_libm COMMAND golden_test)
set_tests_properties(golden_without_fma_libm PROPERTIES
  ENVIRONMENT "GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA,-AVX2,-AVX512F")

# critter learn under mpirun (tests/mpi_test.sh), in every build with MPI.
if(CRITTER_MPI)
  add_test(NAME mpi_learn
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh $<TARGET_FILE:critter_cli>
                   ${MPIEXEC_EXECUTABLE} ${CMAKE_BINARY_DIR}/mpi_test)
  # Open MPI keeps some allocations to the end of the process, which LeakSanitizer would report.
  set_tests_properties(mpi_learn PROPERTIES TIMEOUT 120 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()

# The formatting check: every C++ file must be as clang-format writes it.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME clang_format
           COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${CLANG_FORMAT} -DROOT=${PROJECT_SOURCE_DIR}
                   -P ${PROJECT_SOURCE_DIR}/scripts/check_format.cmake)
endif()

# The demo's report in headless Chromium; the screenshot is kept in artifacts/ of the build.
add_test(NAME report_in_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/report_browser_test.sh $<TARGET_FILE:critter_cli>
                 ${CMAKE_BINARY_DIR}/artifacts)
set_tests_properties(report_in_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180)
target_link_libraries(top_eigen_test PRIVATE Eigen3::Eigen)
target_link_libraries(action_space_test PRIVATE Eigen3::Eigen)
target_link_libraries(golden_test PRIVATE Eigen3::Eigen)

# An installed critter used as a library by examples/cpp, through find_package alone.
add_test(NAME example_consumer
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/example_consumer_test.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/example)
set_tests_properties(example_consumer PROPERTIES TIMEOUT 300)

# The Python module's tests (pytest), with the command line for comparisons.
if(CRITTER_BUILD_PYTHON)
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_module PROPERTIES
    TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CRITTER_EXE=$<TARGET_FILE:critter_cli>;CRITTER_SHARED_DIR=${CRITTER_SHARED_DIR}")
endif()
