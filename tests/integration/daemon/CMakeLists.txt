# fbpfd end to end on loopback: the daemon library in the test's process and the executable.
fbpf_test(NAME test_fbpfd SOURCES daemon_test.cpp
  LIBS fbpf::daemon fbpf_udp_crazyflie fbpf::drivers_mocap_natnet
  LABELS integration threads
  DEPENDS fbpfd TIMEOUT 240)
# fbpfd flying the live simulated world (fbpf::world_live): missions, stop, SIGTERM, start-up
# without the mocap server. Labelled threads: the TSan suite flies the short flights too.
fbpf_test(NAME test_fbpfd_flight SOURCES flight_test.cpp
  LIBS fbpf::daemon fbpf::world_live
  LABELS integration threads
  DEPENDS fbpfd TIMEOUT 600)
# The latency profile (profile start|report|stop, --profile DIR on SIGTERM) and the PlotJuggler
# telemetry datagrams, on a daemon flying the live world (docs/profiling.md). Labelled threads:
# the TSan suite runs the profile's rings and drains too (tests/tsan.supp: GDAL inside imwrite).
fbpf_test(NAME test_fbpfd_profile SOURCES profile_test.cpp
  LIBS fbpf::daemon fbpf::world_live
  LABELS integration threads
  DEPENDS fbpfd TIMEOUT 300)
# Two fbpfd, one per vehicle, in one live world of two vehicles (fbpfd@.service): each flies its
# own, both on the one NatNet multicast stream.
fbpf_test(NAME test_fbpfd_multi SOURCES multi_flight_test.cpp
  LIBS fbpf::daemon fbpf::world_live
  LABELS integration threads
  TIMEOUT 120)
# The libusb path: fbpfd's radio:// link through the fake Crazyradio (umockdev) bridged to the
# live world.
if(TARGET fbpf::fake_crazyradio)
  fbpf_test(NAME test_fbpfd_radio SOURCES radio_flight_test.cpp
    LIBS fbpf::daemon fbpf::world_live fbpf::fake_crazyradio
    LABELS umockdev integration WRAPPER ${FBPF_UMOCKDEV_WRAPPER} TIMEOUT 240)
endif()
# The notify protocol (READY, STATUS, WATCHDOG, STOPPING) with the test as systemd: the
# executable with no devices, and the daemon flying the live world with a stalled control step.
fbpf_test(NAME test_fbpfd_notify SOURCES notify_test.cpp
  LIBS fbpf::daemon fbpf::world_live
  LABELS integration
  DEPENDS fbpfd TIMEOUT 180)
# The journal sink (PRIORITY=, FBPF_EVENT=, FBPF_STATE=) with the test as journald, and the
# fbpfd executable sending to it.
fbpf_test(NAME test_fbpfd_journal SOURCES journal_test.cpp
  LIBS fbpf::daemon spdlog::spdlog
  LABELS integration
  DEPENDS fbpfd TIMEOUT 60)
# The flight log, flown (docs/flight-log.md): a flight's MCAP file read by the project's reader
# and the reference one (@mcap/core, installed by scripts/setup.sh; skipped without it), and
# what a SIGKILL in the air leaves. Labelled threads: the TSan suite runs the control → log and
# command → log rings of the flight log.
fbpf_test(NAME test_fbpfd_flight_log SOURCES flight_log_test.cpp
  LIBS fbpf::daemon fbpf::world_live fbpf::core_log
  LABELS integration threads
  DEPENDS fbpfd fbpf TIMEOUT 240)
