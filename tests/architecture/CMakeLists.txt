# Checks of the repository itself: the include layering of docs/architecture.md
# and that every document the code cites is in the repository.
foreach(name layering citations)
  add_test(NAME architecture/${name}_test
           COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.py ${PROJECT_SOURCE_DIR})
endforeach()
