#include "daemon/common/config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/common/range_error.hpp"
#include "tests/support/config_errors.hpp"

namespace fbpf::config {
namespace {

TEST(Config, EmptyFileGivesDefaults) {
  const auto c = parse_config("", "empty.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->fbpf.lambda, 0.45);
  EXPECT_FALSE(c->fbpf.pc_px.has_value());
}

TEST(Config, ReadsEveryFbpfKey) {
  const auto c = parse_config(R"(
[fbpf]
lambda = 0.1
theta_cs_deg = 10
r_px = 40
s_px = 120.5
pc_px = [100, 200.5]
repulsive_weight = 0.25
)",
                              "t.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->fbpf.lambda, 0.1);
  EXPECT_NEAR(c->fbpf.theta_cs_hat_rad, 10.0 * core::kDegToRad, 1e-15);
  EXPECT_DOUBLE_EQ(c->fbpf.r_px, 40.0);
  EXPECT_DOUBLE_EQ(c->fbpf.s_px, 120.5);
  ASSERT_TRUE(c->fbpf.pc_px.has_value());
  EXPECT_DOUBLE_EQ(c->fbpf.pc_px->y(), 200.5);
  EXPECT_DOUBLE_EQ(c->fbpf.repulsive_weight, 0.25);
}

using testing::expect_error;

TEST(Config, ErrorsNameFileLineAndKey) {
  expect_error("[fbpf]\nlambda = 1.5\n",
               "cfg.toml:2: fbpf.lambda: 1.5 is out of range: must be in [0, 1]");
  expect_error("[fbpf]\n\nlamda = 0.5\n", "cfg.toml:3: fbpf.lamda: unknown key");
  expect_error("[fbpf]\nr_px = \"fifty\"\n",
               "cfg.toml:2: fbpf.r_px: expected a number, found a string");
  expect_error("[fbpf]\ns_px = 0\n",
               "cfg.toml:2: fbpf.s_px: 0 is out of range: must be in (0, inf]");
  expect_error("[fbpf]\ntheta_cs_deg = 360\n",
               "cfg.toml:2: fbpf.theta_cs_deg: 360 is out of range: must be in (0, 360)");
  expect_error("[fbpf]\npc_px = [1]\n", "cfg.toml:2: fbpf.pc_px: expected an array of 2 numbers");
  expect_error("[fbfp]\nlambda = 0.5\n", "cfg.toml:1: fbfp: unknown table");
  expect_error("fbpf = 3\n", "cfg.toml:1: fbpf: expected a table");
}

TEST(RangeError, OneShapeForEveryRange) {
  const auto e = range_error("lambda", 1.5, Interval{.min = 0.0, .max = 1.0});
  EXPECT_EQ(e.error().message, "lambda: 1.5 is out of range: must be in [0, 1]");
  EXPECT_EQ(e.error().field, "lambda");
  EXPECT_EQ(to_string(Interval{.min = 0.0, .min_open = true}), "in (0, inf]");
  EXPECT_EQ(range_error("k", 0.1, "> 0").error().message, "k: 0.1 is out of range: must be > 0");
  EXPECT_TRUE(check_range("x", 1.0, {.min = 1.0, .max = 2.0}));
  EXPECT_FALSE(check_range("x", 1.0, {.min = 1.0, .max = 2.0, .min_open = true}));
  EXPECT_FALSE(check_range("x", std::nan(""), {}));
  // The same words from a component's validate() and from the reader's own ranges.
  core::pf::FieldParams p;
  p.lambda = 1.5;
  EXPECT_EQ(core::pf::validate(p).error().message, e.error().message);
}

TEST(Config, SyntaxErrorsNameLineAndColumn) {
  const auto c = parse_config("[fbpf]\nlambda = = 2\n", "bad.toml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().message.rfind("bad.toml:2:", 0), 0U) << c.error().message;
}

TEST(Config, ShippedDefaultFileLoadsAndMatchesDefaults) {
  const auto c = load_config(std::filesystem::path(FBPF_SOURCE_DIR) / "config" / "fbpf.toml");
  ASSERT_TRUE(c.has_value()) << c.error().message;
  const core::pf::FieldParams defaults;
  EXPECT_DOUBLE_EQ(c->fbpf.lambda, defaults.lambda);
  EXPECT_NEAR(c->fbpf.theta_cs_hat_rad, defaults.theta_cs_hat_rad, 1e-15);
  EXPECT_DOUBLE_EQ(c->fbpf.r_px, defaults.r_px);
  EXPECT_DOUBLE_EQ(c->fbpf.s_px, defaults.s_px);
}

TEST(Config, MissingFileSaysSo) {
  const auto c = load_config("/nonexistent/fbpf.toml");
  ASSERT_FALSE(c.has_value());
  EXPECT_EQ(c.error().message, "/nonexistent/fbpf.toml: cannot read: No such file or directory");
}

TEST(Config, OversizedFileIsRefusedUnread) {
  const auto path = std::filesystem::temp_directory_path() / "fbpf_config_test_oversized.toml";
  std::ofstream(path) << std::string(kMaxTextFileBytes + 1, '#');
  const auto c = load_config(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(c.has_value());
  EXPECT_NE(c.error().message.find("larger than the limit of 1048576 bytes"), std::string::npos)
      << c.error().message;
}

// Every path a configuration names is read from the configuration's folder when relative, so a
// config with its calibration and clip beside it works from any directory (issue 19, point 3).
TEST(Config, RelativePathsResolveAgainstTheConfigFolder) {
  const auto dir = std::filesystem::temp_directory_path() / "fbpf_config_test_relative" / "cfg";
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& camera_uri, const std::string& calibration) {
    std::ofstream(dir / "fbpf.toml") << "[camera]\nuri = \"" << camera_uri
                                     << "\"\n[vision]\ncalibration = \"" << calibration << "\"\n";
    return load_config(dir / "fbpf.toml");
  };
  const std::string d = dir.string();
  const auto rel = write("file://clips/run1.mp4?rate=0", "../calib/cam.yaml");
  ASSERT_TRUE(rel.has_value()) << rel.error().message;
  EXPECT_EQ(rel->vision.calibration_file, (dir.parent_path() / "calib" / "cam.yaml").string());
  EXPECT_EQ(rel->camera.uri, "file://" + d + "/clips/run1.mp4?rate=0");
  const auto images = write("images://frames/*.png", "cam.yaml");
  ASSERT_TRUE(images.has_value()) << images.error().message;
  EXPECT_EQ(images->camera.uri, "images://" + d + "/frames/*.png");
  EXPECT_EQ(images->vision.calibration_file, d + "/cam.yaml");
  const auto sim = write("sim://camera.sock", "/abs/cam.yaml");
  ASSERT_TRUE(sim.has_value()) << sim.error().message;
  EXPECT_EQ(sim->camera.uri, "sim://" + d + "/camera.sock");
  // Absolute paths and device nodes stay as written.
  EXPECT_EQ(sim->vision.calibration_file, "/abs/cam.yaml");
  const auto absolute = write("images:///data/run1/*.png?loop=1", "/abs/cam.yaml");
  ASSERT_TRUE(absolute.has_value()) << absolute.error().message;
  EXPECT_EQ(absolute->camera.uri, "images:///data/run1/*.png?loop=1");
  const auto device = write("v4l2:///dev/video0", "/abs/cam.yaml");
  ASSERT_TRUE(device.has_value()) << device.error().message;
  EXPECT_EQ(device->camera.uri, "v4l2:///dev/video0");
  std::filesystem::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace fbpf::config
