# Links to the Crazyflie: Crazyradio PA / 2.0 through libusb, CRTP over UDP, and the radio thread.
fbpf_library(NAME drivers_radio
  SOURCES uri.cpp link.cpp crazyradio.cpp radio_link.cpp udp_link.cpp radio_worker.cpp open_link.cpp
          link_tools.cpp toc_cache.cpp log_param_client.cpp
  PUBLIC fbpf::core_proto_crtp fbpf::core_rt fbpf::platform
  PRIVATE PkgConfig::LIBUSB nlohmann_json::nlohmann_json)
