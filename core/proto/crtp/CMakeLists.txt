# CRTP, the Crazyflie's packet protocol: pure encoders and decoders (research/crtp.md).
fbpf_library(NAME core_proto_crtp
  SOURCES packet.cpp quaternion.cpp commander.cpp localization.cpp service.cpp downlink.cpp
  PUBLIC fbpf::core_common)
