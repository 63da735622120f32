# The command line as scripts use it: exit statuses, messages, output folders, interruption.
rupert_test(test_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.c ARGS $<TARGET_FILE:rupert> TIMEOUT 300)
add_dependencies(test_cli rupert)
