add_executable(sphereocc-demo sphereocc_demo.cpp)
target_link_libraries(sphereocc-demo PRIVATE sphereocc_app ZLIB::ZLIB)
install(TARGETS sphereocc-demo)

# End to end: progress, files, both protocols against numpy, files fed back, errors.
add_test(NAME demo/sphereocc_demo_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_demo_test.py $<TARGET_FILE:sphereocc-demo>)
