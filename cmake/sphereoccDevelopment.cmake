# Settings for building sphereocc's own tests, benchmarks and examples; never
# seen by consumers.
option(SPHEREOCC_NATIVE "Compile tests, benchmarks and examples for this CPU (-march=native)" ON)
# OFF; ON (or address): AddressSanitizer and UndefinedBehaviorSanitizer;
# thread: ThreadSanitizer (scripts/test runs the concurrency tests under it).
set(SPHEREOCC_SANITIZE OFF CACHE STRING "Sanitizers: OFF, ON (address and undefined behaviour) or thread")
set_property(CACHE SPHEREOCC_SANITIZE PROPERTY STRINGS OFF ON address thread)
option(SPHEREOCC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(SPHEREOCC_WERROR "Treat compiler warnings as errors in the repository's own targets" ON)

set(CMAKE_CXX_EXTENSIONS OFF)
set(SPHEREOCC_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python interpreter with numpy and torch, the oracle of the tests")

# sphereocc_dev: what every target of this repository compiles with.
add_library(sphereocc_dev INTERFACE)
target_link_libraries(sphereocc_dev INTERFACE sphereocc::sphereocc)
# GCC 12 reports its own AVX-512 intrinsics (_mm512_undefined_*, which
# initialise a register with itself) as maybe or certainly uninitialised when
# xsimd inlines them (GCC bug 105593, fixed in 13), and a memcpy overlap
# inside std::string's operator+(const char*, std::string&&) (-Wrestrict, GCC
# bug 105329); neither warning says anything about our code.
target_compile_options(sphereocc_dev INTERFACE -Wall -Wextra -Wpedantic -Werror=return-type)
if(SPHEREOCC_WERROR)
  target_compile_options(sphereocc_dev INTERFACE -Werror)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(sphereocc_dev INTERFACE -Wno-maybe-uninitialized -Wno-restrict)
  if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13 AND SPHEREOCC_NATIVE)
    target_compile_options(sphereocc_dev INTERFACE -Wno-uninitialized)
  endif()
endif()
if(SPHEREOCC_NATIVE)
  target_compile_options(sphereocc_dev INTERFACE -march=native)
endif()
if(SPHEREOCC_SANITIZE STREQUAL "thread")
  target_compile_options(sphereocc_dev INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(sphereocc_dev INTERFACE -fsanitize=thread)
elseif(SPHEREOCC_SANITIZE)
  target_compile_options(sphereocc_dev INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(sphereocc_dev INTERFACE -fsanitize=address,undefined)
endif()

# Adds every subdirectory of DIR that has a CMakeLists.txt, so that each area
# (geometry, grid, sampling, ...) owns its own list of targets.
function(sphereocc_add_areas dir)
  file(GLOB children LIST_DIRECTORIES true "${dir}/*")
  foreach(child IN LISTS children)
    if(IS_DIRECTORY "${child}" AND EXISTS "${child}/CMakeLists.txt")
      add_subdirectory("${child}")
    endif()
  endforeach()
endfunction()
