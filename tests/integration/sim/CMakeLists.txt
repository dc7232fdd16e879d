fbpf_test(NAME test_closed_loop
  SOURCES closed_loop_test.cpp
  LIBS fbpf::world fbpf::platform nlohmann_json::nlohmann_json
  LABELS integration
  TIMEOUT 300
  DEPENDS fbpf)

# The live world over loopback: CRTP over UDP, NatNet, the sim:// camera, with their threads.
fbpf_test(NAME test_live_world
  SOURCES live_world_test.cpp
  LIBS fbpf::world_live fbpf::drivers_radio fbpf::drivers_camera fbpf::drivers_mocap_natnet
       fbpf::platform
  LABELS integration threads
  TIMEOUT 120)

# config/sim.toml against the paper setup, and `fbpf sim` end to end (URIs, a climb, truth.csv,
# the figures).
fbpf_test(NAME test_sim_cli
  SOURCES sim_cli_test.cpp
  LIBS fbpf::world_live fbpf::app_config fbpf::drivers_radio fbpf::platform fbpf::opencv
  LABELS integration
  TIMEOUT 120
  DEPENDS fbpf)
