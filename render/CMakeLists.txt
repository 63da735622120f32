# render/: off-screen OpenGL renderer and movie writer.  Consumes frame data, knows nothing
# of the integrator.
file(GLOB RUPERT_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_render STATIC ${RUPERT_RENDER_SOURCES})
target_include_directories(rupert_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_render PUBLIC m)
