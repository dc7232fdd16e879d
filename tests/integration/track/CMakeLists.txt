fbpf_test(NAME test_track_command
  SOURCES track_command_test.cpp
  LIBS fbpf_test_vision_render fbpf::opencv nlohmann_json::nlohmann_json
  LABELS integration
  DEPENDS fbpf)
