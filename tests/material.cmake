rupert_test(test_material SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_material.c)
