add_executable(sphereocc-sim sphereocc_sim.cpp)
target_link_libraries(sphereocc-sim PRIVATE sphereocc_app)
install(TARGETS sphereocc-sim)

# End to end: files written and read back with numpy, determinism, usage errors.
add_test(NAME sim/sphereocc_sim_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_sim_test.py $<TARGET_FILE:sphereocc-sim>)
