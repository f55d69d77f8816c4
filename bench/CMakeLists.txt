find_package(benchmark REQUIRED)

foreach(name IN ITEMS critter_world_bench history_csv_bench sense_statistics_bench amvf_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE critter_testing benchmark::benchmark_main critter_warnings)
endforeach()

# Plain programs that print figures.
add_executable(critter_wander critter_wander.cpp)
target_link_libraries(critter_wander PRIVATE critter_testing critter_warnings)
add_executable(critter_stages critter_stages.cpp)
target_link_libraries(critter_stages PRIVATE critter_testing fmt::fmt critter_warnings)
