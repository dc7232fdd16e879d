# NatNet (OptiTrack Motive) codec: every message, every bitstream version from 2.0 to 4.2+.
fbpf_library(NAME core_proto_natnet
  SOURCES decode.cpp decode_frame.cpp decode_model.cpp encode.cpp latency.cpp
  PUBLIC fbpf::core_common)
