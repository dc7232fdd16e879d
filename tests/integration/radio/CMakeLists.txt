# `fbpf radio ...` as a user runs it: against the UDP Crazyflie, and through the fake Crazyradio
# (tests/drivers/radio), plain or bridged to the UDP Crazyflie.
if(TARGET fbpf::fake_crazyradio)
  fbpf_test(NAME test_radio_tool SOURCES radio_tool_test.cpp
    LIBS fbpf::core_proto_crtp fbpf::fake_crazyradio fbpf::udp_crazyflie
    LABELS umockdev integration WRAPPER ${FBPF_UMOCKDEV_WRAPPER} TIMEOUT 120 DEPENDS fbpf)
endif()
