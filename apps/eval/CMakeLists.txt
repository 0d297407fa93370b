add_executable(sphereocc-eval sphereocc_eval.cpp)
target_link_libraries(sphereocc-eval PRIVATE sphereocc_app)
install(TARGETS sphereocc-eval)

# End to end: directories written with numpy, figures checked against the
# numpy oracle, shards merged, hostile inputs rejected.
add_test(NAME eval/sphereocc_eval_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sphereocc_eval_test.py $<TARGET_FILE:sphereocc-eval>)
add_test(NAME eval/detection_eval_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/detection_eval_test.py $<TARGET_FILE:sphereocc-eval>)
add_test(NAME eval/rayiou_eval_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/rayiou_eval_test.py $<TARGET_FILE:sphereocc-eval>)
