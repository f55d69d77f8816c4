# A program that uses critter as a library: build it against an installed critter with
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(critter_example LANGUAGES CXX)

find_package(critter 0.1 REQUIRED)
add_executable(learn_and_reload learn_and_reload.cpp)
target_link_libraries(learn_and_reload PRIVATE critter::critter)
