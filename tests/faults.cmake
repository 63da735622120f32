# The fault-injection suite: every tests/faults/case_*.py is one test, run with the system
# python3 (h5py comes from Debian's python3-h5py).  A case file may name ctest labels on a
# line "# labels: slow".  faults_totals runs after the cases and prints the totals.
find_program(RUPERT_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT RUPERT_PYTHON3)
  find_program(RUPERT_PYTHON3 python3)
endif()
file(GLOB RUPERT_FAULT_CASES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/faults/case_*.py)
list(SORT RUPERT_FAULT_CASES)
set(RUPERT_FAULT_RESULTS ${CMAKE_CURRENT_BINARY_DIR}/faults-results)
add_test(NAME faults_setup COMMAND ${CMAKE_COMMAND} -E rm -rf ${RUPERT_FAULT_RESULTS})
set_tests_properties(faults_setup PROPERTIES FIXTURES_SETUP faults LABELS faults)
set(RUPERT_FAULT_ENV
  RUPERT=$<TARGET_FILE:rupert> RUPERT_SOURCE_DIR=${CMAKE_SOURCE_DIR} FAULTS_RESULTS=${RUPERT_FAULT_RESULTS}
  PYTHONDONTWRITEBYTECODE=1)
if(RUPERT_SANITIZE)
  list(APPEND RUPERT_FAULT_ENV
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0")
endif()
foreach(f ${RUPERT_FAULT_CASES})
  get_filename_component(name ${f} NAME_WE)
  string(REGEX REPLACE "^case_" "faults_" tname ${name})
  add_test(NAME ${tname} COMMAND ${RUPERT_PYTHON3} ${f} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  file(STRINGS ${f} labels REGEX "^# labels: ")
  string(REGEX REPLACE "^# labels: *" "" labels "${labels}")
  string(REPLACE " " ";" labels "faults ${labels}")
  set_tests_properties(${tname} PROPERTIES ENVIRONMENT "${RUPERT_FAULT_ENV}" FIXTURES_REQUIRED faults
    LABELS "${labels}" SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
add_test(NAME faults_totals COMMAND ${RUPERT_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/faults/totals.py ${RUPERT_FAULT_RESULTS})
set_tests_properties(faults_totals PROPERTIES FIXTURES_CLEANUP faults LABELS faults)
