# `fbpf experiment`: arena files, the trials, the report (also linked by its tests).
fbpf_library(NAME experiment
  SOURCES arena_file.cpp experiment.cpp experiment_report.cpp
  PUBLIC fbpf::core_sim_loop fbpf::app_config fbpf::opencv)

fbpf_executable(NAME fbpf
  SOURCES main.cpp field_command.cpp field_figure.cpp demo_frame.cpp track_command.cpp
          experiment_command.cpp
  LIBS fbpf::experiment fbpf::core_fbpf fbpf::core_vision fbpf::app_config fbpf::opencv spdlog::spdlog nlohmann_json::nlohmann_json
       CLI11::CLI11)
target_include_directories(fbpf PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(fbpf PRIVATE FBPF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
