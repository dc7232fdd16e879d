fbpf_executable(NAME fbpf
  SOURCES main.cpp field_command.cpp field_figure.cpp demo_frame.cpp track_command.cpp
  LIBS fbpf::core_fbpf fbpf::core_vision fbpf::app_config fbpf::opencv spdlog::spdlog nlohmann_json::nlohmann_json
       CLI11::CLI11)
target_include_directories(fbpf PRIVATE ${PROJECT_SOURCE_DIR})
