# Rectangular plates: the node count, a gripped strip against the closed forms, its symmetry, the scene's checks.
rupert_test(test_rectangle SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_rectangle.c ${CMAKE_CURRENT_SOURCE_DIR}/gripped_plate.c TIMEOUT 120 LABELS rectangle)
