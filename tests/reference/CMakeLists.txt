# Python tests of the PyTorch reference model (tools/reference/sphereocc_ref),
# run with the interpreter that has torch; each file mirrors one module.
foreach(name config geometry sampling model internimage init weights convert images run)
  add_test(NAME reference/${name}_test
           COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.py)
endforeach()
