// What the card offers, through probe_v4l2 and through the fbpf camera tool (record, probe) run
// as a child process, against the fake card (fake_v4l2_device.hpp).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <linux/videodev2.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "drivers/camera/v4l2_probe.hpp"
#include "tests/drivers/camera/v4l2_test_support.hpp"

namespace fbpf::drivers::camera {
namespace {

using test::FakeV4l2Config;
using test::FakeV4l2Device;

TEST(V4l2Probe, ReportsWhatTheCardOffers) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.formats = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_GREY};
  auto fake = FakeV4l2Device::create(config);
  auto p = probe_v4l2(fake->dev_path());
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->driver, "fakegrab");
  ASSERT_EQ(p->formats.size(), 2U);
  EXPECT_EQ(p->formats[0].fourcc, "YUYV");
  ASSERT_EQ(p->formats[0].sizes.size(), 1U);
  EXPECT_EQ(p->formats[0].sizes[0].width_px, 720);
  ASSERT_EQ(p->formats[0].sizes[0].rates_hz.size(), 1U);
  EXPECT_NEAR(p->formats[0].sizes[0].rates_hz[0], 29.97, 0.01);
  ASSERT_EQ(p->inputs.size(), 2U);
  EXPECT_TRUE(p->inputs[0].analog);
  ASSERT_EQ(p->controls.size(), 1U);
  EXPECT_EQ(p->controls[0].name, "Brightness");
  EXPECT_EQ(p->timestamp_clock, "monotonic");
  EXPECT_EQ(p->timestamp_source, "end of frame");
}

// The tools run as child processes against the fake: they inherit the preload and the
// testbed's UMOCKDEV_DIR, and their ioctls land in this process's fake.
std::string run(const std::string& command, int& status) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) {
    status = -1;
    return out;
  }
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, p) != nullptr)
    out += buffer;
  status = ::pclose(p);
  return out;
}

TEST(CameraTool, RecordWritesFramesAndTheirTimestamps) {
  SKIP_UNLESS_PRELOADED();
  FakeV4l2Config config;
  config.rate_hz = 0.0;
  auto fake = FakeV4l2Device::create(config);
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("fbpf-cam-record-" + std::to_string(::getpid()));
  int status = 0;
  const std::string summary =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera record " + fake->uri() +
              "?field=top --frames 4 --out " + out.string(),
          status);
  ASSERT_EQ(status, 0) << summary;
  EXPECT_NE(summary.find("\"recorded\":4"), std::string::npos) << summary;
  std::ifstream csv(out / "frames.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "index,sequence,t_ns,received_t_ns,field,width_px,height_px,file");
  int rows = 0;
  while (std::getline(csv, line)) {
    std::stringstream row(line);
    std::string index, sequence, t_ns, received, field, w, h, file;
    std::getline(row, index, ',');
    std::getline(row, sequence, ',');
    std::getline(row, t_ns, ',');
    std::getline(row, received, ',');
    std::getline(row, field, ',');
    std::getline(row, w, ',');
    std::getline(row, h, ',');
    std::getline(row, file, ',');
    EXPECT_EQ(field, "top");
    EXPECT_EQ(h, "240");
    EXPECT_LE(std::stoll(t_ns), std::stoll(received));
    const cv::Mat png = cv::imread((out / file).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(png.rows, 240);
    const auto seq = static_cast<std::uint32_t>(std::stoul(sequence));
    int bad = 0;
    for (int y = 0; y < png.rows; ++y) {
      for (int x = 0; x < png.cols; ++x) {
        if (png.at<std::uint8_t>(y, x) != FakeV4l2Device::pattern(seq, x, 2 * y)) ++bad;
      }
    }
    EXPECT_EQ(bad, 0) << file;
    ++rows;
  }
  EXPECT_EQ(rows, 4);
  std::filesystem::remove_all(out);
}

TEST(CameraTool, ProbeReportsTheCardAndAFrame) {
  SKIP_UNLESS_PRELOADED();
  auto fake = FakeV4l2Device::create({});
  int status = 0;
  const std::string text =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera probe " + fake->uri(), status);
  ASSERT_EQ(status, 0) << text;
  for (const char* want : {"fbpf fake analog grabber", "YUYV", "720x480", "29.97", "Composite",
                           "Brightness", "monotonic, end of frame", "frame:      sequence"}) {
    EXPECT_NE(text.find(want), std::string::npos) << want << " missing in:\n" << text;
  }
  const std::string json =
      run(std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf camera probe --json " + fake->uri(),
          status);
  ASSERT_EQ(status, 0) << json;
  EXPECT_NE(json.find("\"timestamp_source\":\"end of frame\""), std::string::npos) << json;
}

}  // namespace
}  // namespace fbpf::drivers::camera
