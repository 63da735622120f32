# mpi: the same results on any number of MPI ranks (docs/scaling.md).  Release builds with
# MPI only: a sanitizer build is serial, and mpirun's start-up under it tells nothing.
if(RUPERT_MPI AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT RUPERT_SANITIZE)
  add_test(NAME test_mpi
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh $<TARGET_FILE:rupert> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  # Up to 4 ranks on the 2 cores: alone, so that the timed fault cases do not run beside it.
  set_tests_properties(test_mpi PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
endif()
