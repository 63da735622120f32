# Scene loader: the bad-scene corpus, --set, base files, round trip, shipped scenes.
rupert_test(test_scene SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_scene.c TIMEOUT 120 LABELS scene)

# libFuzzer target for the loader.  rupert_engine is built without fuzzer instrumentation,
# so the loader's few sources are compiled again here with it.
if(RUPERT_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RUPERT_FUZZ=ON needs clang (cmake -DCMAKE_C_COMPILER=clang)")
  endif()
  set(RUPERT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer -g -O1)
  # The scene reader is every src/scene*.c (the loader, its tree, schema, checks and writer).
  file(GLOB RUPERT_SCENE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/scene*.c)
  add_executable(fuzz_scene ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scene.c
    ${RUPERT_SCENE_SOURCES} ${CMAKE_SOURCE_DIR}/src/derive.c ${CMAKE_SOURCE_DIR}/src/error.c
    ${CMAKE_SOURCE_DIR}/src/material.c
    ${CMAKE_SOURCE_DIR}/src/toughness.c)
  target_include_directories(fuzz_scene PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(fuzz_scene PRIVATE ${RUPERT_FUZZ_FLAGS})
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_scene PRIVATE PkgConfig::YAML m)
endif()
