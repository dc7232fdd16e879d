# drivers/camera: one frame-source interface (camera.hpp), its backends and the factory.
fbpf_library(NAME drivers_camera
  SOURCES camera.cpp capture_thread.cpp luma_pool.cpp luma_convert.cpp options.cpp open_camera.cpp
          v4l2_camera.cpp v4l2_open.cpp v4l2_probe.cpp sim_stream.cpp sim_stream_sender.cpp
          sim_camera.cpp video_file_camera.cpp
  PUBLIC fbpf::core_common fbpf::core_rt fbpf::core_vision fbpf::platform
  PRIVATE fbpf::opencv)
# The YUYV -> luma loop must be vectorised whatever the build type (docs/realtime.md §8).
set_source_files_properties(luma_convert.cpp PROPERTIES COMPILE_OPTIONS "-O3")
