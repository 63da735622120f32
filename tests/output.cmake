# output: docs/output.md against the HDF5 files of a real coarse run, in both directions.
rupert_test(test_output_docs SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_output_docs.c TIMEOUT 300)
set_tests_properties(test_output_docs PROPERTIES SKIP_RETURN_CODE 77)
