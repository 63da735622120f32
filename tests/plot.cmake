# tests/plot.cmake: the plotting library's tick arithmetic, number formatting and rendering.
rupert_test(test_plot SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plot.c LIBS rupert_plot
            LABELS plot TIMEOUT 120)
