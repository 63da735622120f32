# writer: run.h5's writer thread, and HDF5 entered from several threads at once.
foreach(part threads frozen failure lock)
  rupert_test(test_writer_${part} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_writer.c ARGS ${part} TIMEOUT 120)
endforeach()
