# xdmf: the ParaView sidecars of a run, opened in pvpython by both XDMF readers.  Labelled
# slow: three pvpython starts take about 15 s, and the sanitizers have nothing to see in them.
rupert_test(test_xdmf SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_xdmf.c TIMEOUT 300 LABELS slow)
set_tests_properties(test_xdmf PROPERTIES SKIP_RETURN_CODE 77)
