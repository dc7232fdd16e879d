# CRTP, the Crazyflie's packet protocol: pure encoders and decoders (docs/crtp.md).
fbpf_library(NAME core_proto_crtp
  SOURCES packet.cpp quaternion.cpp commander.cpp localization.cpp service.cpp downlink.cpp
          toc.cpp log.cpp param.cpp
  PUBLIC fbpf::core_common)
