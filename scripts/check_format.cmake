# Fails when any C++ file of the project differs from what clang-format would write.
file(GLOB_RECURSE sources
  ${ROOT}/include/*.hpp ${ROOT}/src/*.cpp ${ROOT}/src/*.hpp ${ROOT}/apps/*.cpp
  ${ROOT}/tests/*.cpp ${ROOT}/tests/*.hpp ${ROOT}/bench/*.cpp ${ROOT}/testing/*.cpp
  ${ROOT}/testing/*.hpp ${ROOT}/examples/*.cpp ${ROOT}/python/*.cpp ${ROOT}/python/*.hpp
  ${ROOT}/fuzz/*.cpp ${ROOT}/fuzz/*.hpp)
execute_process(COMMAND ${CLANG_FORMAT} --dry-run --Werror ${sources}
                RESULT_VARIABLE result ERROR_VARIABLE errors)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "clang-format: these files need formatting "
                      "(run: clang-format -i <file>):\n${errors}")
endif()
