# The damped Verlet stability limit against its recurrence, and the energy-budget bound.
rupert_test(test_budget SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_budget.c TIMEOUT 60)
