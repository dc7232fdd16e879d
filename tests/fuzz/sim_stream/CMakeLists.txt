# Seeds: a format announcement followed by a frame, one with rows wider than the width (stride
# padding), and a bad header (make_seed_corpus.cpp wrote corpus/).
fbpf_fuzz(NAME fuzz_sim_stream SOURCES fuzz_sim_stream.cpp LIBS fbpf::drivers_camera
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(FBPF_FUZZ)
  fbpf_executable(NAME sim_stream_make_seed_corpus SOURCES make_seed_corpus.cpp
    LIBS fbpf::drivers_camera)
endif()
