# study/: the orchestration of many runs (the paper workflow, sweeps): one launcher of child
# runs and typed access to their results.  Links the engine; the command line calls it.
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
file(GLOB RUPERT_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_study STATIC ${RUPERT_STUDY_SOURCES})
target_include_directories(rupert_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_study PUBLIC rupert_engine PkgConfig::JANSSON)
