# study/: the orchestration of many runs (the paper workflow, sweeps): one launcher of child
# runs and the paper's panels.  The command line calls it; it reads the runs' results and
# draws their frames and panels through view/.
file(GLOB RUPERT_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(rupert_study STATIC ${RUPERT_STUDY_SOURCES})
target_include_directories(rupert_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rupert_study PUBLIC rupert_view)
target_compile_definitions(rupert_study PRIVATE RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
