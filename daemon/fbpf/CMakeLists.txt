# `fbpf experiment`: the trials and the report (also linked by its tests).
fbpf_library(NAME experiment
  SOURCES experiment.cpp experiment_report.cpp
  PUBLIC fbpf::world
  PRIVATE fbpf::platform fbpf::flight_log_topics)
target_compile_definitions(fbpf_experiment PRIVATE FBPF_VERSION="${PROJECT_VERSION}")

fbpf_executable(NAME fbpf
  SOURCES main.cpp field_command.cpp field_figure.cpp demo_frame.cpp
  natnet_command.cpp
  radio_command.cpp
  camera_command.cpp
  track_command.cpp
  experiment_command.cpp
  sim_command.cpp
  log_command.cpp
  LIBS fbpf::experiment fbpf::world_live fbpf::core_fbpf fbpf::app_config fbpf::opencv spdlog::spdlog
       nlohmann_json::nlohmann_json CLI11::CLI11 fbpf::cli_reference fbpf::core_log
       fbpf::drivers_mocap_natnet
       fbpf::drivers_radio
       fbpf::drivers_camera
       fbpf::core_vision
       fbpf::platform)
target_include_directories(fbpf PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(fbpf PRIVATE FBPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
