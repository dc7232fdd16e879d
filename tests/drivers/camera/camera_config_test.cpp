// The [camera] table of the configuration file.
#include <gtest/gtest.h>

#include "daemon/common/config.hpp"

namespace fbpf::config {
namespace {

TEST(CameraConfig, TheShippedFileHoldsTheDefaults) {
  auto c = load_config(FBPF_SOURCE_DIR "/config/fbpf.toml");
  ASSERT_TRUE(c) << c.error().message;
  const drivers::camera::Options defaults;
  EXPECT_EQ(c->camera.uri, defaults.uri);
  EXPECT_EQ(c->camera.width_px, defaults.width_px);
  EXPECT_EQ(c->camera.field, defaults.field);
  EXPECT_EQ(c->camera.buffers, defaults.buffers);
  EXPECT_EQ(c->camera.timeout_ms, defaults.timeout_ms);
  EXPECT_EQ(c->camera.rate_hz, defaults.rate_hz);
}

TEST(CameraConfig, ReadsEveryKey) {
  auto c = parse_config(R"([camera]
uri = "sim:///tmp/x.sock"
field = "alternate"
format = "grey"
standard = "pal"
input = 1
buffers = 6
pool_slots = 5
reopen_min_ms = 20
reopen_max_ms = 200
timeout_ms = 250
rate_hz = 0
loop = true
)",
                        "t.toml");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->camera.uri, "sim:///tmp/x.sock");
  EXPECT_EQ(c->camera.field, drivers::camera::Field::kAlternate);
  EXPECT_EQ(c->camera.format, drivers::camera::FormatChoice::kGrey);
  EXPECT_EQ(c->camera.standard, drivers::camera::VideoStandard::kPal);
  EXPECT_EQ(c->camera.input, 1);
  EXPECT_EQ(c->camera.buffers, 6);
  EXPECT_EQ(c->camera.pool_slots, 5);
  EXPECT_EQ(c->camera.reopen_max_ms, 200);
  EXPECT_EQ(c->camera.timeout_ms, 250);
  EXPECT_TRUE(c->camera.loop);
}

TEST(CameraConfig, ErrorsNameFileLineAndKey) {
  for (const char* text : {"[camera]\nfield = \"odd\"\n", "[camera]\nbuffers = 1\n",
                           "[camera]\nuri = \"/dev/video0\"\n", "[camera]\ncolour = 1\n",
                           "[camera]\nreopen_min_ms = 500\nreopen_max_ms = 100\n"}) {
    auto c = parse_config(text, "t.toml");
    ASSERT_FALSE(c) << text;
    EXPECT_NE(c.error().message.find("t.toml:"), std::string::npos) << c.error().message;
    EXPECT_NE(c.error().message.find("camera."), std::string::npos) << c.error().message;
  }
}

}  // namespace
}  // namespace fbpf::config
