# The documentation's cross-references and the study's citation.
rupert_test(test_docs SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_docs.c TIMEOUT 30)
