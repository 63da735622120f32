# scale/: how numbers become colours and tick marks, shared by the renderer (render/) and the
# figure panels (plot/), so that a frame's colour bar and a panel's axis agree.  Pure C.
file(GLOB RUPERT_SCALE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_scale STATIC ${RUPERT_SCALE_SOURCES})
target_include_directories(rupert_scale PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_scale PUBLIC m)
