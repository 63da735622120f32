# study/: the orchestration of many runs (the paper workflow, sweeps): one launcher of child
# runs, typed access to their results, the paper's panels.  The command line calls it; it
# uses the command line's frame bridge (frames.h), analysis panels (figures.h) and logging.
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
file(GLOB RUPERT_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_study STATIC ${RUPERT_STUDY_SOURCES})
target_include_directories(rupert_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(rupert_study PRIVATE ${CMAKE_SOURCE_DIR}/src/cli)
target_link_libraries(rupert_study PUBLIC rupert_engine rupert_render rupert_plot PkgConfig::JANSSON)
target_compile_definitions(rupert_study PRIVATE RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
