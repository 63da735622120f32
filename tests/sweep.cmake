# sweep: `rupert sweep` end to end on the built binary: table, plots, failing runs, the disk
# error against a, the rotated lattice through a sweep.
rupert_test(test_sweep SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.c ARGS $<TARGET_FILE:rupert> TIMEOUT 300)
add_dependencies(test_sweep rupert)
# Runs alone: its runs take both cores, and under that load the frame writer's two threads
# can leave a gap in frames/ when the disk fills (faults_enospc, "everything" near 95 %).
set_tests_properties(test_sweep PROPERTIES RUN_SERIAL TRUE)
