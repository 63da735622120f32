# `rupert paper` end to end at a = 0.6 mm: files, CSV columns, summary rows, reuse of runs.
# One to three minutes in a Release build on two shared cores: labelled slow, so CI runs it
# in a step of its own and not under the sanitizers.
rupert_test(test_paper SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_paper.c ARGS $<TARGET_FILE:rupert> TIMEOUT 600
            LABELS slow)
add_dependencies(test_paper rupert)
if(RUPERT_SANITIZE)
  # The bond-level movie renders in this process: Mesa's exit-time allocations are suppressed.
  set_tests_properties(test_paper PROPERTIES
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
