add_library(fbpf_bench_summary STATIC summary.cpp)
target_link_libraries(fbpf_bench_summary PUBLIC benchmark::benchmark PRIVATE fbpf::build_flags)
target_include_directories(fbpf_bench_summary PUBLIC ${PROJECT_SOURCE_DIR})

fbpf_bench(NAME bench_fbpf SOURCES bench_fbpf.cpp LIBS fbpf_bench_summary fbpf::core_fbpf)
if(TARGET fbpf::camera_fake_v4l2)
  fbpf_bench(NAME bench_camera SOURCES bench_camera.cpp
             LIBS fbpf_bench_summary fbpf::drivers_camera fbpf::camera_fake_v4l2)
endif()
