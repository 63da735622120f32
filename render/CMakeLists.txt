# render/: off-screen OpenGL renderer and movie writer.  Consumes frame data, knows nothing
# of the integrator.
find_package(Threads REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(AV REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
find_program(GLAD_EXECUTABLE glad REQUIRED)

# GL 3.3 core loader, generated at build time; entry points are loaded through the backend's
# GetProcAddress, so no libGL is linked.
set(GLAD_DIR ${CMAKE_CURRENT_BINARY_DIR}/glad)
add_custom_command(
  OUTPUT ${GLAD_DIR}/src/gl.c ${GLAD_DIR}/include/glad/gl.h
  COMMAND ${GLAD_EXECUTABLE} --api gl:core=3.3 --extensions "" --quiet --reproducible
          --out-path ${GLAD_DIR} c
  COMMENT "Generating the GL 3.3 core loader with glad"
  VERBATIM)
set_source_files_properties(${GLAD_DIR}/src/gl.c PROPERTIES COMPILE_OPTIONS "-w")

# Shaders embedded as byte arrays; render_options.shader_dir can still load them from disk.
file(GLOB RUPERT_SHADERS CONFIGURE_DEPENDS
     ${CMAKE_SOURCE_DIR}/shaders/*.vert ${CMAKE_SOURCE_DIR}/shaders/*.frag)
set(SHADER_C ${CMAKE_CURRENT_BINARY_DIR}/shaders_builtin.c)
add_custom_command(
  OUTPUT ${SHADER_C}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SHADER_C} "-DFILES=${RUPERT_SHADERS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  DEPENDS ${RUPERT_SHADERS} ${CMAKE_CURRENT_SOURCE_DIR}/embed_shaders.cmake
  COMMENT "Embedding shaders"
  VERBATIM)

file(GLOB RUPERT_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_render STATIC ${RUPERT_RENDER_SOURCES} ${GLAD_DIR}/src/gl.c ${SHADER_C})
target_include_directories(rupert_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(rupert_render PRIVATE ${GLAD_DIR}/include)
target_compile_definitions(rupert_render PRIVATE
  RUPERT_FONT_DEFAULT="/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf")
target_link_libraries(rupert_render PUBLIC rupert_scale
  PkgConfig::OSMESA PkgConfig::EGL PkgConfig::PNG PkgConfig::DEFLATE PkgConfig::FREETYPE PkgConfig::AV
  Threads::Threads m)
