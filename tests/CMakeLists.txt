find_package(Catch2 2.13 REQUIRED)

# The paper's LaTeX source is not part of the repository. The taxonomy tests
# check the library's tables against it when a copy is at SPHEREOCC_PAPER
# (the project's workspace keeps one beside the checkout), else they say so
# and run only their hand-transcribed checks.
set(SPHEREOCC_PAPER "${PROJECT_SOURCE_DIR}/../shared/seed/spheriverse-sphereocc-paper.tex" CACHE FILEPATH
    "The Spheriverse/SphereOcc paper's LaTeX source, for the taxonomy tests")

# One Catch2 main for all test programs: it is the slowest file to compile.
add_library(sphereocc_catch_main STATIC support/catch_main.cpp)
target_link_libraries(sphereocc_catch_main PUBLIC Catch2::Catch2 sphereocc_dev)
target_include_directories(sphereocc_catch_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(sphereocc_catch_main PUBLIC
  SPHEREOCC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPHEREOCC_PYTHON="${SPHEREOCC_PYTHON}"
  SPHEREOCC_PAPER="${SPHEREOCC_PAPER}")

# sphereocc_add_test(NAME source...): a Catch2 program registered with ctest
# under its area's name, e.g. geometry/erp_test.
function(sphereocc_add_test name)
  get_filename_component(area "${CMAKE_CURRENT_SOURCE_DIR}" NAME)
  set(target "${area}_${name}")
  add_executable(${target} ${ARGN})
  target_link_libraries(${target} PRIVATE sphereocc_catch_main)
  add_test(NAME "${area}/${name}" COMMAND ${target})
endfunction()

sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})
