# snap: HDF5 files written and read back, interrupted writers, h5py and XDMF readability.
rupert_test(test_snap SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_snap.c TIMEOUT 120)
