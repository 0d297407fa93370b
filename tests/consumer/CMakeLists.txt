# Two consumer projects, built and run by ctest: one finds an installed
# sphereocc with find_package, one adds the source tree with add_subdirectory.
set(stage "${CMAKE_CURRENT_BINARY_DIR}/stage")
set(flags "")
if(SPHEREOCC_SANITIZE STREQUAL "thread")
  set(flags "-fsanitize=thread")
elseif(SPHEREOCC_SANITIZE)
  set(flags "-fsanitize=address,undefined -fno-sanitize-recover=all")
endif()

add_test(NAME consumer/install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${stage})
set_tests_properties(consumer/install PROPERTIES FIXTURES_SETUP sphereocc_staged)

add_test(NAME consumer/find_package
  COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
    ${CMAKE_CURRENT_SOURCE_DIR}/find_package ${CMAKE_CURRENT_BINARY_DIR}/find_package
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DCMAKE_PREFIX_PATH=${stage} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
                    "-DCMAKE_CXX_FLAGS=${flags}"
    --test-command consumer)
set_tests_properties(consumer/find_package PROPERTIES FIXTURES_REQUIRED sphereocc_staged)

add_test(NAME consumer/add_subdirectory
  COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
    ${CMAKE_CURRENT_SOURCE_DIR}/add_subdirectory ${CMAKE_CURRENT_BINARY_DIR}/add_subdirectory
    --build-generator ${CMAKE_GENERATOR}
    --build-options -DSPHEREOCC_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
                    "-DCMAKE_CXX_FLAGS=${flags}"
    --test-command consumer)
