# study: the orchestration's pieces on their own: summary.json and analysis.h5 read as typed
# values, and the child-run launcher (exit status, signals, peak memory, the error line).
rupert_test(test_study SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_study.c LIBS rupert_study rupert_view)
