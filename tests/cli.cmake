# The command line as scripts use it: exit statuses, messages, output folders, interruption.
rupert_test(test_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.c LIBS rupert_view ARGS $<TARGET_FILE:rupert> TIMEOUT 300)
add_dependencies(test_cli rupert)
if(RUPERT_SANITIZE)
  # rupert render draws in the child processes: Mesa's exit-time allocations are suppressed.
  set_tests_properties(test_cli PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
