# The radio links through their real code paths: UDP against a peer on loopback, the Crazyradio
# through the real libusb against a behavioural fake dongle served by umockdev.
fbpf_test(NAME test_radio_udp SOURCES uri_test.cpp udp_link_test.cpp
  LIBS fbpf::drivers_radio LABELS unit threads)
fbpf_test(NAME test_radio_udev_rules SOURCES udev_rules_test.cpp)
# A simulated Crazyflie over UDP on loopback, for the link tools and `fbpf radio` tests.
add_library(fbpf_udp_crazyflie STATIC udp_crazyflie.cpp)
add_library(fbpf::udp_crazyflie ALIAS fbpf_udp_crazyflie)
target_include_directories(fbpf_udp_crazyflie PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fbpf_udp_crazyflie PUBLIC fbpf::core_proto_crtp fbpf::core_sim_log_param
                      PRIVATE fbpf::build_flags)

pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0)
if(UMOCKDEV_FOUND)
  # The fake Crazyradio for any test (tests/integration too: `if(TARGET fbpf::fake_crazyradio)`,
  # then WRAPPER ${FBPF_UMOCKDEV_WRAPPER} and LABELS umockdev). FakeRadioOptions::bridge_udp_port
  # puts a CRTP peer over UDP (a simulated world) behind it.
  add_library(fbpf_fake_crazyradio STATIC fake_crazyradio.cpp fake_dongle.cpp)
  add_library(fbpf::fake_crazyradio ALIAS fbpf_fake_crazyradio)
  target_include_directories(fbpf_fake_crazyradio PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(fbpf_fake_crazyradio PUBLIC fbpf::core_proto_crtp
                        PRIVATE fbpf::build_flags PkgConfig::UMOCKDEV)
  # fbpfd's traffic (100 Hz setpoints plus queued poses) through a RadioWorker on the fake.
  add_library(fbpf_radio_traffic STATIC radio_traffic.cpp)
  target_link_libraries(fbpf_radio_traffic PUBLIC fbpf::drivers_radio fbpf_fake_crazyradio
                        PRIVATE fbpf::build_flags)
  # Also labelled `unit`, so the ASan+UBSan suite runs them too. umockdev-wrapper puts the
  # preload library before ASan's runtime, which ASan refuses by default: the wrapper turns that
  # check off (verify_asan_link_order=0) and keeps the asan preset's other options. Other builds
  # ignore ASAN_OPTIONS.
  set(umockdev_wrapper env ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=1:abort_on_error=1
      umockdev-wrapper)
  set(FBPF_UMOCKDEV_WRAPPER ${umockdev_wrapper} CACHE INTERNAL
      "umockdev-wrapper with the ASan options, for tests that use the fake Crazyradio")
  fbpf_test(NAME test_crazyradio SOURCES crazyradio_test.cpp radio_worker_test.cpp
    LIBS fbpf::drivers_radio fbpf_fake_crazyradio fbpf_radio_traffic
    LABELS umockdev unit WRAPPER ${umockdev_wrapper} TIMEOUT 120)
  # request-reply, the protocol probe and the echo over UDP, the probe and the scan on the fake.
  # ... and through the fake in bridge mode to the UDP Crazyflie.
  fbpf_test(NAME test_radio_link_tools SOURCES link_tools_test.cpp crazyradio_bridge_test.cpp
    LIBS fbpf::drivers_radio fbpf_fake_crazyradio fbpf_udp_crazyflie fbpf_radio_traffic
    LABELS umockdev unit WRAPPER ${umockdev_wrapper} TIMEOUT 120)
else()
  message(STATUS "umockdev-1.0 not found: the fake-Crazyradio tests are not built "
                 "(scripts/deps/radio.txt lists the packages)")
endif()
# The log and param client against the simulated Crazyflie's services over a lossy link.
fbpf_test(NAME test_radio_log_param SOURCES log_param_client_test.cpp
  LIBS fbpf::drivers_radio fbpf::core_sim_log_param LABELS unit)
