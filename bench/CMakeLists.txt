find_package(benchmark REQUIRED)

foreach(name IN ITEMS critter_world_bench history_csv_bench sense_statistics_bench amvf_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE critter::critter benchmark::benchmark_main critter_warnings)
endforeach()

# Plain programs that print figures.
add_executable(critter_wander critter_wander.cpp)
target_link_libraries(critter_wander PRIVATE critter::critter critter_warnings)
add_executable(critter_stages critter_stages.cpp)
target_link_libraries(critter_stages PRIVATE critter::critter fmt::fmt critter_warnings)
target_include_directories(sense_statistics_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
