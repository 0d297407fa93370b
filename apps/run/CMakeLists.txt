add_executable(sphereocc-run sphereocc_run.cpp)
target_link_libraries(sphereocc-run PRIVATE sphereocc_app ZLIB::ZLIB)
install(TARGETS sphereocc-run)

# End to end against the PyTorch reference: labels, logits, sparse rows, errors.
add_test(NAME run/sphereocc_run_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_run_test.py $<TARGET_FILE:sphereocc-run>)

# Batch mode: listing, sharding, skip and resume, failures, kill and resume.
add_test(NAME run/sphereocc_run_batch_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_run_batch_test.py $<TARGET_FILE:sphereocc-run>)
