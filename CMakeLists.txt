# rupert: residually stressed glass fragmentation on a triangular bond network.
cmake_minimum_required(VERSION 3.25)
project(rupert VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)          # ISO C: no silent FMA contraction, results are reproducible
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O3")
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RUPERT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RUPERT_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# MPI domain decomposition of the dynamic stage (docs/scaling.md): on when an MPI is found.
# The sanitizer build is serial by default: LeakSanitizer counts OpenMPI's own allocations.
find_package(MPI COMPONENTS C QUIET)
set(RUPERT_MPI_DEFAULT ${MPI_C_FOUND})
if(RUPERT_SANITIZE)
  set(RUPERT_MPI_DEFAULT OFF)
endif()
option(RUPERT_MPI "Build with MPI: mpirun -np N rupert run SCENE splits the plate's rows" ${RUPERT_MPI_DEFAULT})
if(RUPERT_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "RUPERT_MPI is on but no MPI for C was found (Debian: libopenmpi-dev)")
endif()

add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter -Werror)
add_compile_definitions(_POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
if(RUPERT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenMP REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
# HDF5: an MPI build takes Debian's OpenMPI build of it (libhdf5-openmpi-dev), whose MPI-IO
# driver lets every rank write its own rows of a snapshot (docs/scaling.md, Outputs); the
# serial build keeps the serial library.  Both are installed side by side.
# (Two prefixes: pkg-config's found libraries are cached under the prefix.)
if(RUPERT_MPI)
  pkg_check_modules(HDF5_OPENMPI REQUIRED IMPORTED_TARGET hdf5-openmpi)
  set(RUPERT_HDF5 PkgConfig::HDF5_OPENMPI)
else()
  pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
  set(RUPERT_HDF5 PkgConfig::HDF5)
endif()
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)

# The engine: knows nothing of GL, video or plotting.
file(GLOB RUPERT_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.c)
list(REMOVE_ITEM RUPERT_ENGINE_SOURCES ${CMAKE_SOURCE_DIR}/src/main.c)
add_library(rupert_engine STATIC ${RUPERT_ENGINE_SOURCES})
# field.c reads no errno after sqrt: without the errno branch its frame loop vectorises.
set_source_files_properties(src/field.c PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# step.c's pass-1 loops and step_energy.c's generic loop select between the bonds a node
# has and none; with trapping math GCC keeps the arithmetic of a select's arm behind a
# branch (it might raise a flag) and the loop scalar.  No flag is read, and no value changes
# (no reassociation, contraction or finite-math assumption comes with it).
set_source_files_properties(src/step.c src/step_energy.c PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
target_include_directories(rupert_engine PUBLIC ${CMAKE_SOURCE_DIR}/src)
# The version, one place: `rupert --version` and the files' rupert_version attribute.
target_compile_definitions(rupert_engine PUBLIC RUPERT_VERSION="${PROJECT_VERSION}")
target_link_libraries(rupert_engine PUBLIC OpenMP::OpenMP_C ${RUPERT_HDF5} PkgConfig::YAML PkgConfig::LIBDEFLATE m)
if(RUPERT_MPI)
  target_link_libraries(rupert_engine PUBLIC MPI::MPI_C)
  target_compile_definitions(rupert_engine PUBLIC RUPERT_MPI=1)
endif()
message(STATUS "rupert: MPI ${RUPERT_MPI}")

add_subdirectory(scale)
add_subdirectory(plot)
add_subdirectory(render)
add_subdirectory(view)
add_subdirectory(study)

file(GLOB RUPERT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.c)
add_executable(rupert src/main.c ${RUPERT_CLI_SOURCES})
target_link_libraries(rupert PRIVATE rupert_study rupert_view rupert_engine rupert_render rupert_plot)
target_compile_definitions(rupert PRIVATE RUPERT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

enable_testing()
add_subdirectory(tests)
