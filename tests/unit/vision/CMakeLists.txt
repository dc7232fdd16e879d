add_library(fbpf_test_vision_render STATIC render.cpp)
target_link_libraries(fbpf_test_vision_render PUBLIC fbpf::opencv PRIVATE fbpf::build_flags)
target_include_directories(fbpf_test_vision_render PUBLIC ${PROJECT_SOURCE_DIR})

fbpf_test(NAME test_vision
  SOURCES tracker_test.cpp camera_model_test.cpp calibration_file_test.cpp
  LIBS fbpf::core_vision fbpf_test_vision_render)

# Its own program: the counting malloc replaces the allocator of the whole process.
fbpf_test(NAME test_vision_alloc
  SOURCES tracker_alloc_test.cpp
  LIBS fbpf::core_vision fbpf_test_vision_render fbpf_test_alloc_counter)

fbpf_test(NAME test_vision_config
  SOURCES vision_config_test.cpp
  LIBS fbpf::app_config)
