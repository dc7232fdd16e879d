fbpf_library(NAME core_control
  SOURCES params.cpp flight_state.cpp pid.cpp goal_controller.cpp
          command_shaper.cpp inner_loops.cpp failsafe_monitors.cpp
          flight_state_machine.cpp output_stage.cpp flight_controller.cpp
  PUBLIC fbpf::core_common fbpf::core_fbpf Eigen3::Eigen)
