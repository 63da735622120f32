# plot/: figure panels drawn with cairo (PNG, PDF, SVG).  Knows nothing of GL or the engine.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf cairo-svg cairo-png fontconfig)
file(GLOB RUPERT_PLOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_plot STATIC ${RUPERT_PLOT_SOURCES})
target_include_directories(rupert_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_plot PUBLIC rupert_scale PkgConfig::CAIRO m)
