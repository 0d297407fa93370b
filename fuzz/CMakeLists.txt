# Fuzz targets of the sphereocc::io parsers, one <name>_fuzz.cpp each with a
# seed corpus in corpus/<name>/.
#
# Normal builds (any compiler): each target is a replay program, registered
# with ctest as fuzz/<name>, that runs every corpus file through the target, so
# scripts/test replays the corpus in the release and the sanitizer build.
# With -DSPHEREOCC_FUZZ=ON (clang only): each target is a libFuzzer program
# built with -fsanitize=fuzzer,address,undefined; docs/io.md says how to run it.
option(SPHEREOCC_FUZZ "Build the fuzz targets as libFuzzer programs (clang only)" OFF)
if(SPHEREOCC_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SPHEREOCC_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
endif()

# sphereocc_add_fuzz_target(NAME [libraries...])
function(sphereocc_add_fuzz_target name)
  set(target ${name}_fuzz)
  add_executable(${target} ${name}_fuzz.cpp)
  target_link_libraries(${target} PRIVATE sphereocc_dev ${ARGN})
  if(SPHEREOCC_FUZZ)
    target_compile_definitions(${target} PRIVATE SPHEREOCC_LIBFUZZER)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_test(NAME fuzz/${name} COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
endfunction()

find_package(ZLIB REQUIRED)

sphereocc_add_fuzz_target(safetensors)
sphereocc_add_fuzz_target(npy)
sphereocc_add_fuzz_target(npz ZLIB::ZLIB)
sphereocc_add_fuzz_target(image ZLIB::ZLIB)
sphereocc_add_fuzz_target(config)
