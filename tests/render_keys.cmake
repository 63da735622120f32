# The render keys of a scene in a run's own frames (coarse case-2 runs through the command
# line), one ctest entry per key.
add_executable(test_render_keys ${CMAKE_CURRENT_SOURCE_DIR}/test_render_keys.c ${CMAKE_CURRENT_SOURCE_DIR}/testlib.c)
target_include_directories(test_render_keys PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/render)
target_link_libraries(test_render_keys PRIVATE rupert_engine rupert_render rupert_view)
target_compile_definitions(test_render_keys PRIVATE
  RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" RUPERT_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(test_render_keys rupert)
foreach(part field magnify bonds fragments)
  add_test(NAME test_render_keys_${part} COMMAND test_render_keys $<TARGET_FILE:rupert> ${part}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_render_keys_${part} PROPERTIES TIMEOUT 300 LABELS render)
  if(RUPERT_SANITIZE)
    set_tests_properties(test_render_keys_${part} PROPERTIES
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
  endif()
endforeach()
