# The NatNet client (OptiTrack Motive over UDP), a NatNet server for tests and `fbpf natnet
# serve`, and the pcap/pcapng reader of `fbpf natnet decode`.
pkg_check_modules(PCAP REQUIRED IMPORTED_TARGET libpcap)
fbpf_library(NAME drivers_mocap_natnet
  SOURCES capture_file.cpp natnet_options.cpp natnet_client.cpp natnet_receiver.cpp natnet_server.cpp
          udp.cpp
  PUBLIC fbpf::core_proto_natnet fbpf::platform
  PRIVATE PkgConfig::PCAP)
