fbpf_library(NAME core_sim
  SOURCES floor_map.cpp camera_renderer.cpp quadrotor.cpp mocap.cpp crazyflie_firmware.cpp
  PUBLIC fbpf::core_common fbpf::core_proto_crtp fbpf::core_vision fbpf::opencv Eigen3::Eigen)

# The closed loop flies the real tracker, potential field and controller in the world above.
fbpf_library(NAME core_sim_loop
  SOURCES closed_loop.cpp
  PUBLIC fbpf::core_sim fbpf::core_adapters fbpf::core_vision fbpf::core_control fbpf::core_fbpf)

# The simulated Crazyflie's log and param services and its battery, on their own: the UDP test
# peer and the fake Crazyradio's users need them without the renderer.
fbpf_library(NAME core_sim_log_param SOURCES log_param_service.cpp battery.cpp
  PUBLIC fbpf::core_proto_crtp)
