fbpf_library(NAME core_sim
  SOURCES floor_map.cpp camera_renderer.cpp quadrotor.cpp mocap.cpp
  PUBLIC fbpf::core_common fbpf::opencv Eigen3::Eigen)
