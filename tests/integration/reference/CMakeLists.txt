fbpf_test(NAME test_cli_reference SOURCES reference_test.cpp
  LABELS integration
  DEPENDS fbpf fbpfd fbpfctl fbpf_reference)
target_include_directories(test_cli_reference PRIVATE ${PROJECT_SOURCE_DIR})
