fbpf_test(NAME test_closed_loop
  SOURCES closed_loop_test.cpp
  LIBS fbpf::world fbpf::platform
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
