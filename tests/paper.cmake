# `rupert paper` end to end at a = 0.6 mm: files, CSV columns, summary rows, reuse of runs.
rupert_test(test_paper SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_paper.c ARGS $<TARGET_FILE:rupert> TIMEOUT 600)
add_dependencies(test_paper rupert)
