add_executable(sphereocc-360 sphereocc_360.cpp)
target_link_libraries(sphereocc-360 PRIVATE sphereocc_app ZLIB::ZLIB)
install(TARGETS sphereocc-360)

# End to end against the numpy reference of tools/spherical_image_oracle.py.
add_test(NAME 360/sphereocc_360_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_360_test.py $<TARGET_FILE:sphereocc-360>)
