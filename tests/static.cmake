# The static stage (docs/model.md §3-5): uniform and closed-form eigenstrain solutions,
# self-equilibrium, the study's node count, determinism, the eps_b refusal, the cache, the
# rotated lattice.
rupert_test(test_static SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_static.c TIMEOUT 300)
rupert_test(test_static_disk SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_static_disk.c TIMEOUT 300)
rupert_test(test_static_rotation SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_static_rotation.c TIMEOUT 300)
