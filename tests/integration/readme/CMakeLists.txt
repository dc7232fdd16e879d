# Every command line the README's tool sections show, run as a user would (issue 19).
fbpf_test(NAME test_readme SOURCES readme_test.cpp
  LIBS fbpf::opencv fbpf::core_proto_natnet nlohmann_json::nlohmann_json
  LABELS integration TIMEOUT 300 DEPENDS fbpf)
# natnet serve and listen use NatNet's own ports (1510, 1511) as the README writes them.
set_tests_properties(test_readme PROPERTIES RESOURCE_LOCK fbpf_natnet_default_ports)
