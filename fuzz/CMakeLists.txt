# Fuzz targets (libFuzzer, clang): the history readers, the importers and the JSON loaders, each
# run by ctest for a fixed number of executions from the seed corpus in corpus/<target>/, and by
# scripts/fuzz.sh for as long as asked.
set(CRITTER_FUZZ_RUNS 50000 CACHE STRING "Executions of each fuzz target in ctest")
foreach(name IN ITEMS fuzz_history_csv fuzz_history_npy fuzz_import fuzz_model_json)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE critter::critter critter_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  if(CRITTER_BUILD_TESTS)
    # New inputs go to the build's folder, before the seeds: the sources stay as they are.
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
    add_test(NAME ${name}
             COMMAND $<TARGET_FILE:${name}> -runs=${CRITTER_FUZZ_RUNS} -seed=1 -max_len=8192
                     -rss_limit_mb=1024 -timeout=10 ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  endif()
endforeach()
