fbpf_test(NAME test_cli_reference SOURCES reference_test.cpp
  LABELS integration
  DEPENDS fbpf fbpfd fbpfctl fbpf_reference)
target_include_directories(test_cli_reference PRIVATE ${PROJECT_SOURCE_DIR})
fbpf_test(NAME test_cli_behaviour SOURCES cli_behaviour_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS integration
  DEPENDS fbpf fbpfd fbpfctl)
target_compile_definitions(test_cli_behaviour PRIVATE FBPF_VERSION_TEXT="${PROJECT_VERSION}")
target_include_directories(test_cli_behaviour PRIVATE ${PROJECT_SOURCE_DIR})
