rupert_test(test_solve SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_solve.c TIMEOUT 300)

# The full-size timing of the static stage (601 x 694 nodes): a benchmark, not a test.
add_executable(bench_solve ${CMAKE_SOURCE_DIR}/bench/bench_solve.c)
target_link_libraries(bench_solve PRIVATE rupert_engine)
