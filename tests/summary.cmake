rupert_test(test_summary SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_summary.c LIBS rupert_view)
