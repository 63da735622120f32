# dynamic: the damped-Verlet stage: waves, stability, hard cases, crack faces, symmetry,
# restart, thread determinism, stage counts and the energy budget.
add_executable(bench_step ${CMAKE_SOURCE_DIR}/bench/bench_step.c)
target_link_libraries(bench_step PRIVATE rupert_engine)
target_compile_definitions(bench_step PRIVATE RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
foreach(part budget stability fragment threads)
  rupert_test(test_dynamic_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic.c ARGS ${part} TIMEOUT 300)
endforeach()
foreach(part p s surface)
  rupert_test(test_dynamic_waves_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic_waves.c ARGS ${part} TIMEOUT 600)
endforeach()
foreach(part lone shatter fast nu narrow)
  rupert_test(test_dynamic_hard_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamic_hard.c ARGS ${part} TIMEOUT 600)
endforeach()
