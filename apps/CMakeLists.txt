sphereocc_add_areas(${CMAKE_CURRENT_SOURCE_DIR})

# The Dask driver (tools/distributed/) on a LocalCluster of 2 workers: shards
# of a synthetic dataset predicted and evaluated, a failed shard retried, the
# merged report against one process's.
add_test(NAME distributed/sphereocc_dask_test
         COMMAND ${SPHEREOCC_PYTHON} ${PROJECT_SOURCE_DIR}/tools/distributed/sphereocc_dask_test.py
                 $<TARGET_FILE:sphereocc-run> $<TARGET_FILE:sphereocc-eval> $<TARGET_FILE:sphereocc-sim>)
