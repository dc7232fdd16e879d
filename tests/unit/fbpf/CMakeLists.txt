fbpf_test(NAME test_fbpf
  SOURCES potential_field_test.cpp image_body_map_test.cpp
  LIBS fbpf::core_fbpf)
