# Seeds: a complete three-chunk file, the same cut inside its second chunk, the magic alone.
fbpf_fuzz(NAME fuzz_mcap SOURCES fuzz_mcap.cpp LIBS fbpf::core_log
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
