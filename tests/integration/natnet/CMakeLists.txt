fbpf_test(NAME test_natnet_tool
  SOURCES natnet_tool_test.cpp
  LIBS nlohmann_json::nlohmann_json fbpf::core_common fbpf::core_proto_natnet fbpf::platform
  LABELS integration
  DEPENDS fbpf)
