# Fracture energy and toughness as the threshold: conversions, the one-of-three rule, refusal.
rupert_test(test_toughness SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_toughness.c TIMEOUT 120 LABELS toughness)
