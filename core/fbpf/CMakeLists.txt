fbpf_library(NAME core_fbpf
  SOURCES potential_field.cpp image_body_map.cpp field_map.cpp
  PUBLIC fbpf::core_common Eigen3::Eigen)
