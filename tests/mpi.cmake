# mpi: the same results on any number of MPI ranks (docs/scaling.md).  Release builds with
# MPI only: a sanitizer build is serial, and mpirun's start-up under it tells nothing.
# rupert_mpi_test(NAME RANKS n... TIMEOUT s): test NAME_n runs the test executable NAME on n
# ranks under mpirun (oversubscribed, unbound, one thread a rank), alone on the machine.
function(rupert_mpi_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "RANKS" ${ARGN})
  foreach(np ${T_RANKS})
    add_test(NAME ${name}_${np}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe --bind-to none -np ${np} $<TARGET_FILE:${name}>
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${name}_${np} PROPERTIES TIMEOUT ${T_TIMEOUT} RUN_SERIAL TRUE
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_NUM_THREADS=1")
  endforeach()
endfunction()

if(RUPERT_MPI AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT RUPERT_SANITIZE)
  add_test(NAME test_mpi
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_mpi.sh $<TARGET_FILE:rupert> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  # Up to 4 ranks on the 2 cores: alone, so that the timed fault cases do not run beside it.
  set_tests_properties(test_mpi PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  # The static solve split over 1 to 4 ranks against the one-rank solve, in one process.
  rupert_test(test_solve_mpi SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_solve_mpi.c TIMEOUT 120)
  rupert_mpi_test(test_solve_mpi RANKS 2 3 4 TIMEOUT 120)
endif()
# A snapshot written by every rank for its own rows, with no gather (docs/scaling.md, Outputs).
if(RUPERT_MPI)
  add_executable(test_snap_ranks ${CMAKE_CURRENT_SOURCE_DIR}/test_snap_ranks.c ${CMAKE_CURRENT_SOURCE_DIR}/testlib.c)
  target_include_directories(test_snap_ranks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_snap_ranks PRIVATE rupert_engine)
  target_compile_definitions(test_snap_ranks PRIVATE
    RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" RUPERT_BINARY_DIR="${CMAKE_BINARY_DIR}")
  add_test(NAME test_snap_ranks
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/snap_ranks.sh $<TARGET_FILE:test_snap_ranks> ${MPIEXEC_EXECUTABLE}
                   ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(test_snap_ranks PROPERTIES TIMEOUT 120)
endif()
# Each rank holds the dynamic state, and the static stage's fields, of its own rows and halos
# only (docs/scaling.md, Memory per rank): alone, and on 2 and 3 ranks in MPI Release builds.
rupert_test(test_state_ranks SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_state_ranks.c TIMEOUT 120)
rupert_test(test_static_ranks SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_static_ranks.c TIMEOUT 120)
if(RUPERT_MPI AND CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT RUPERT_SANITIZE)
  rupert_mpi_test(test_state_ranks RANKS 2 3 TIMEOUT 120)
  rupert_mpi_test(test_static_ranks RANKS 2 3 TIMEOUT 120)
endif()
