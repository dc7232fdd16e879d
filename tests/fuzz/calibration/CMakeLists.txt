# Seeds: the shipped calibrations (config/calibration) and the key forms the parser reads.
fbpf_fuzz(NAME fuzz_calibration SOURCES fuzz_calibration.cpp LIBS fbpf::core_vision
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
