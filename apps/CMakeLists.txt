sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})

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
