# Third-party dependencies, all from Debian 12's packages (scripts/setup.sh installs them).
# They are linked as SYSTEM so that their headers never trip our warning flags.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d videoio)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)  # ROS and Kalibr calibration files (core/vision/calibration_file)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
# sd_notify(3): fbpfd tells systemd READY, STATUS, WATCHDOG and STOPPING (daemon/fbpfd/notify.hpp).
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(fbpf_opencv INTERFACE)
target_link_libraries(fbpf_opencv INTERFACE ${OpenCV_LIBS})
target_include_directories(fbpf_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
add_library(fbpf::opencv ALIAS fbpf_opencv)

add_library(fbpf_tomlpp INTERFACE)
target_link_libraries(fbpf_tomlpp INTERFACE PkgConfig::TOMLPP)
add_library(fbpf::tomlpp ALIAS fbpf_tomlpp)

if(FBPF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(FBPF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
