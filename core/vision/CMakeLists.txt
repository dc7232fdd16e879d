fbpf_library(NAME core_vision
  SOURCES camera_model.cpp calibration_file.cpp field.cpp pyramid.cpp corners.cpp lucas_kanade.cpp two_view.cpp tracker.cpp
  PUBLIC fbpf::core_common fbpf::opencv
  PRIVATE Eigen3::Eigen yaml-cpp)
