# tests/plot.cmake: the plotting library's tick arithmetic, number formatting and rendering.
rupert_test(test_plot SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plot.c LIBS rupert_plot
            LABELS plot TIMEOUT 120)
# One golden image per kind of analysis panel (lines on log axes with a caption, points with
# reference lines, a path over points, numbered points, steps, an image, an inset, a grid).
rupert_test(test_plot_golden SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plot_golden.c
            LIBS rupert_plot rupert_render LABELS plot TIMEOUT 120)
