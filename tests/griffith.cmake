# Initial flaws, grips and tractions, and the Griffith verification at a coarse size.
rupert_test(test_griffith SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_griffith.c ${CMAKE_CURRENT_SOURCE_DIR}/gripped_plate.c TIMEOUT 300 LABELS griffith)
