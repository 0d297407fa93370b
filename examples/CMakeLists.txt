# Example programs, each built like a user's program and run by ctest under a
# checker: a Python script next to it that makes the example's inputs, runs
# it, and checks its exit status and what it printed or wrote against an
# independent oracle (tools/).

# sphereocc_add_example(NAME SOURCE source CHECK script [LIBRARIES lib...]):
# the program NAME and the test examples/NAME, which runs
# `python3 script <program>` in a fresh temporary directory of the checker's.
function(sphereocc_add_example name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "SOURCE;CHECK" "LIBRARIES")
  add_executable(${name} ${arg_SOURCE})
  target_link_libraries(${name} PRIVATE sphereocc_dev ${arg_LIBRARIES})
  add_test(NAME examples/${name}
           COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${arg_CHECK} $<TARGET_FILE:${name}>)
endfunction()

sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})

# The README's code blocks are examples' files, quoted verbatim.
add_test(NAME examples/readme_quotes
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme_quotes_test.py ${PROJECT_SOURCE_DIR}/README.md
                 examples/outside/find_package/CMakeLists.txt examples/outside/find_package/quickstart.cpp)
