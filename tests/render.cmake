# Renderer tests: golden images, geometry, determinism and errors on both GL backends; the
# render stream and its MP4 checked with ffprobe.
rupert_test(test_render SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_render.c
            LIBS rupert_render ARGS osmesa TIMEOUT 120 LABELS render)
add_test(NAME test_render_egl COMMAND test_render egl WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(test_render_egl PROPERTIES TIMEOUT 120 LABELS render)
rupert_test(test_render_movie SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_render_movie.c
            LIBS rupert_render TIMEOUT 120 LABELS render)
rupert_test(test_render_bonds SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_render_bonds.c
            LIBS rupert_view TIMEOUT 120 LABELS render)
rupert_test(test_frames_view SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_frames_view.c
            LIBS rupert_view TIMEOUT 120 LABELS render)
rupert_test(test_render_strip SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_render_strip.c
            LIBS rupert_render TIMEOUT 120 LABELS render)
target_include_directories(test_render_strip PRIVATE ${CMAKE_SOURCE_DIR}/render)
if(RUPERT_SANITIZE)
  set_tests_properties(test_render test_render_egl test_render_movie test_render_bonds test_frames_view test_render_strip PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
# The colour range of a run's frames and panels (coarse case-2 runs through the command line).
rupert_test(test_render_range SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_render_range.c
            LIBS rupert_view ARGS $<TARGET_FILE:rupert> TIMEOUT 600 LABELS render slow)
add_dependencies(test_render_range rupert)
if(RUPERT_SANITIZE)
  set_tests_properties(test_render_range PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
