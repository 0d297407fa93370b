# The library embedded in a multi-threaded program: concurrent callers of the
# default pool, of networks, accumulators and samplers. scripts/test also runs
# these under ThreadSanitizer (SPHEREOCC_SANITIZE=thread).
sphereocc_add_test(thread_pool_test thread_pool_test.cpp)
sphereocc_add_test(embedding_test embedding_test.cpp)
