# What every program links: the development settings and the project's
# version, which --version prints (cli.hpp).
add_library(sphereocc_app INTERFACE)
target_link_libraries(sphereocc_app INTERFACE sphereocc_dev)
target_compile_definitions(sphereocc_app INTERFACE SPHEREOCC_VERSION="${PROJECT_VERSION}")

sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})

# The option parser: every error path, --help written from the table, --version.
add_executable(apps_cli_test cli_test.cpp)
target_link_libraries(apps_cli_test PRIVATE sphereocc_catch_main sphereocc_app)
add_test(NAME apps/cli_test COMMAND apps_cli_test)

# The programs use the library's public API only: no detail/ header, no detail:: name.
add_test(NAME apps/cli_public_api_test
         COMMAND ${SPHEREOCC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_checks.py --public-api ${CMAKE_CURRENT_SOURCE_DIR})

# The Dask driver (tools/distributed/) on a LocalCluster of 2 workers: shards
# of a synthetic dataset predicted and evaluated, a failed shard retried, the
# merged report against one process's. Not under the sanitizers: the frames
# must be on sphereocc-eval's 200 x 200 x 16 grid, minutes each there; the
# batch code the driver runs is tested in both builds (run/sphereocc_run_batch_test).
if(NOT SPHEREOCC_SANITIZE)
  add_test(NAME distributed/sphereocc_dask_test
           COMMAND ${SPHEREOCC_PYTHON} ${PROJECT_SOURCE_DIR}/tools/distributed/sphereocc_dask_test.py
                   $<TARGET_FILE:sphereocc-run> $<TARGET_FILE:sphereocc-eval> $<TARGET_FILE:sphereocc-sim>)
endif()
