# dynamic: the damped-Verlet stage: waves, stability, hard cases, crack faces, symmetry,
# restart, thread determinism, stage counts, the break search and the energy budget.
add_executable(bench_step ${CMAKE_SOURCE_DIR}/bench/bench_step.c)
target_link_libraries(bench_step PRIVATE rupert_engine)
target_compile_definitions(bench_step PRIVATE RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
foreach(part budget stability fragment threads symmetry counts search masked)
  rupert_test(test_dynamic_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic.c ARGS ${part} TIMEOUT 300)
endforeach()
foreach(part p s surface)
  rupert_test(test_dynamic_waves_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic_waves.c ARGS ${part} TIMEOUT 600)
endforeach()
foreach(part lone shatter fast nu narrow)
  rupert_test(test_dynamic_hard_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic_hard.c ARGS ${part} TIMEOUT 600)
endforeach()
rupert_test(test_dynamic_restart SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic_restart.c TIMEOUT 600)
# Grips and tractions in the dynamic stage: held, ramped, their work and reactions.
foreach(part held ramped traction series)
  rupert_test(test_edges_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_edges.c ARGS ${part} TIMEOUT 300)
endforeach()
# Dynamic fracture in a strip under fixed grips: initiation, crack speed, energy per unit crack.
rupert_test(test_dynfrac SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynfrac.c TIMEOUT 300)
