# The allocation counter the tests use (bench_vision's allocs_per_frame), also without the tests.
if(NOT TARGET fbpf_test_alloc_counter)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/support ${CMAKE_CURRENT_BINARY_DIR}/support)
endif()
add_library(fbpf_bench_summary STATIC summary.cpp)
target_link_libraries(fbpf_bench_summary PUBLIC benchmark::benchmark PRIVATE fbpf::build_flags)
target_include_directories(fbpf_bench_summary PUBLIC ${PROJECT_SOURCE_DIR})

fbpf_bench(NAME bench_fbpf SOURCES bench_fbpf.cpp LIBS fbpf_bench_summary fbpf::core_fbpf)
fbpf_bench(NAME bench_vision
  SOURCES bench_vision.cpp ${PROJECT_SOURCE_DIR}/tests/unit/vision/render.cpp
  LIBS fbpf_bench_summary fbpf::core_vision fbpf::opencv fbpf::platform fbpf_test_alloc_counter)
fbpf_bench(NAME bench_rt SOURCES bench_rt.cpp LIBS fbpf_bench_summary fbpf::platform)
fbpf_bench(NAME bench_rt_loop SOURCES bench_rt_loop.cpp LIBS fbpf_bench_summary fbpf::platform)
fbpf_bench(NAME bench_natnet SOURCES bench_natnet.cpp LIBS fbpf_bench_summary fbpf::core_proto_natnet)
if(TARGET fbpf_fake_crazyradio)
  fbpf_bench(NAME bench_radio SOURCES bench_radio.cpp
    LIBS fbpf_bench_summary fbpf::drivers_radio fbpf_fake_crazyradio fbpf_radio_traffic)
endif()
if(TARGET fbpf::camera_fake_v4l2)
  fbpf_bench(NAME bench_camera SOURCES bench_camera.cpp
             LIBS fbpf_bench_summary fbpf::drivers_camera fbpf::camera_fake_v4l2)
endif()
fbpf_bench(NAME bench_control SOURCES bench_control.cpp LIBS fbpf_bench_summary fbpf::core_control)
fbpf_bench(NAME bench_sim SOURCES bench_sim.cpp LIBS fbpf_bench_summary fbpf::core_sim)
