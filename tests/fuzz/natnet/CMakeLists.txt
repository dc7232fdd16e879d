# Seeds: frames and model definitions from the project's encoder (make_seed_corpus.cpp wrote
# corpus/; run it again after a layout change).
fbpf_fuzz(NAME fuzz_natnet
  SOURCES fuzz_natnet.cpp
  LIBS fbpf::core_proto_natnet
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(FBPF_FUZZ)
  fbpf_executable(NAME natnet_make_seed_corpus SOURCES make_seed_corpus.cpp
    LIBS fbpf::core_proto_natnet)
endif()
