rupert_test(test_outfile SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_outfile.c)
