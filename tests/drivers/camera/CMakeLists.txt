# drivers/camera tests. The V4L2 backend runs against a fake device behind umockdev
# (fake_v4l2_device.hpp); the other sources against files and sockets the tests make.
pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0)

fbpf_test(NAME test_camera
  SOURCES luma_convert_test.cpp options_test.cpp video_file_camera_test.cpp camera_config_test.cpp
  LIBS fbpf::drivers_camera fbpf::app_config fbpf::opencv
  LABELS unit)
# sim:// between threads and processes' sockets: also under TSan (OpenCV's decoders are not).
fbpf_test(NAME test_camera_sim
  SOURCES sim_stream_test.cpp
  LIBS fbpf::drivers_camera
  LABELS unit threads)

if(NOT UMOCKDEV_FOUND)
  message(STATUS "umockdev-1.0 not found: the V4L2 camera tests are not built")
  return()
endif()

fbpf_library(NAME camera_fake_v4l2
  SOURCES fake_v4l2_device.cpp fake_v4l2_ioctl.cpp
  PUBLIC PkgConfig::UMOCKDEV
  PRIVATE fbpf::opencv)

# umockdev works by LD_PRELOAD, and ASan insists on coming first in the library list. Under
# ASan the preload still goes first (umockdev-wrapper prepends it) and ASan's link-order check is
# turned off: umockdev's open/ioctl wrappers resolve before ASan's interceptors and call on to them
# through RTLD_NEXT, so both work (docs/testing.md). The other ASan options are the preset's.
set(camera_umockdev_env "")
if(FBPF_SANITIZE MATCHES "address")
  list(APPEND camera_umockdev_env
       "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:verify_asan_link_order=0")
endif()
fbpf_test(NAME test_camera_v4l2
  SOURCES v4l2_camera_test.cpp v4l2_field_test.cpp v4l2_tools_test.cpp
  LIBS fbpf::drivers_camera fbpf::camera_fake_v4l2 fbpf::opencv fbpf_test_alloc_counter
  LABELS umockdev unit
  WRAPPER umockdev-wrapper
  ENVIRONMENT ${camera_umockdev_env}
  DEPENDS fbpf)
