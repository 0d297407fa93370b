# The projects outside the tree, built and run by ctest as a user would:
# find_package/ against sphereocc installed into a staging prefix, and
# fetch_content/ taking this source tree through FetchContent. Both build the
# README's quick start, whose output the checker compares with numpy.
set(stage "${CMAKE_CURRENT_BINARY_DIR}/stage")
set(flags "")
if(SPHEREOCC_SANITIZE STREQUAL "thread")
  set(flags "-fsanitize=thread")
elseif(SPHEREOCC_SANITIZE)
  set(flags "-fsanitize=address,undefined -fno-sanitize-recover=all")
endif()
set(check ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/quickstart_check.py)

add_test(NAME examples/outside_install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${stage})
set_tests_properties(examples/outside_install PROPERTIES FIXTURES_SETUP sphereocc_staged)

# examples/outside_<project>: builds examples/outside/<project> with the
# given -D options and runs the checker on its quickstart.
function(add_outside_test project)
  add_test(NAME examples/outside_${project}
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
      ${CMAKE_CURRENT_SOURCE_DIR}/${project} ${CMAKE_CURRENT_BINARY_DIR}/${project}
      --build-generator ${CMAKE_GENERATOR}
      --build-options ${ARGN} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} "-DCMAKE_CXX_FLAGS=${flags}"
      --test-command ${check} ${CMAKE_CURRENT_BINARY_DIR}/${project}/quickstart)
endfunction()

add_outside_test(find_package -DCMAKE_PREFIX_PATH=${stage})
set_tests_properties(examples/outside_find_package PROPERTIES FIXTURES_REQUIRED sphereocc_staged)
add_outside_test(fetch_content -DFETCHCONTENT_SOURCE_DIR_SPHEREOCC=${PROJECT_SOURCE_DIR})
