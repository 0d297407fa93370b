# The training pipeline of tools/train: a few iterations, resume, the weights
# in C++ (tests/train/train_smoke_test.py).
add_test(NAME train/train_smoke_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/train_smoke_test.py
                 $<TARGET_FILE:sphereocc-sim> $<TARGET_FILE:sphereocc-run>)
add_test(NAME train/losses_test COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/losses_test.py)
