# Seeds: captures the project's test writer makes (tests/support/pcap_writer.hpp): whole and
# fragmented datagrams, out of order, and bad fragments (make_seed_corpus.cpp wrote corpus/).
fbpf_fuzz(NAME fuzz_pcap
  SOURCES fuzz_pcap.cpp
  LIBS fbpf::drivers_mocap_natnet
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(FBPF_FUZZ)
  fbpf_executable(NAME pcap_make_seed_corpus SOURCES make_seed_corpus.cpp)
  target_include_directories(pcap_make_seed_corpus PRIVATE ${PROJECT_SOURCE_DIR})
endif()
