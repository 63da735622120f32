# view/: what the command line and study/ both show of a run, between them and the engine,
# renderer and plots: the frame bridge (frames.c), the analysis panels (figures.c), typed
# access to a finished run's results (result.c: summary.json through jansson) and the
# terminal's log lines and progress bar (report.c).
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
file(GLOB RUPERT_VIEW_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_view STATIC ${RUPERT_VIEW_SOURCES})
target_include_directories(rupert_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_view PUBLIC rupert_engine rupert_render rupert_plot PkgConfig::JANSSON)
