fbpf_test(NAME test_sim
  SOURCES floor_map_test.cpp camera_renderer_test.cpp camera_renderer_reference_test.cpp
    quadrotor_test.cpp mocap_test.cpp crazyflie_firmware_test.cpp log_param_service_test.cpp
  LIBS fbpf::core_sim fbpf::core_sim_log_param)
