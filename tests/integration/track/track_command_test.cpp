// `fbpf track` as a user runs it: on an image sequence the test renders, --json output checked
// line by line against the issue's schema, the summary, the overlay, and bad input.
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "tests/unit/vision/render.hpp"

namespace {

namespace fs = std::filesystem;

struct Output {
  int status = -1;
  std::string out;
};

Output run(const std::string& args) {
  const std::string command =
      std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf " + args + " 2>/dev/null";
  Output o;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return o;
  std::array<char, 65536> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    o.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  o.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

class TrackCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    suite_dir = fs::temp_directory_path() / ("fbpf_track_test_" + std::to_string(getpid()));
    fs::create_directories(suite_dir / "seq");
    const cv::Mat texture = fbpf::test::make_texture(1024, 11);
    const auto frames = fbpf::test::render_sequence(texture, {}, 6, cv::Size(720, 480), 2.0);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%03zu.png", i);
      cv::imwrite((suite_dir / "seq" / name).string(), frames[i]);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(suite_dir); }
  static fs::path suite_dir;
};

fs::path TrackCommand::suite_dir;

TEST_F(TrackCommand, JsonHasOneObjectPerFrameInTheIssuesSchema) {
  const Output o = run("track " + (suite_dir / "seq").string() + " --json");
  ASSERT_EQ(o.status, 0) << o.out;
  std::istringstream lines(o.out);
  std::string line;
  int frame = 0;
  std::set<std::uint64_t> previous_new;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::ordered_json::parse(line);
    std::vector<std::string> keys;
    for (const auto& [key, value] : j.items())
      keys.push_back(key);
    EXPECT_EQ(keys, (std::vector<std::string>{"frame", "inliers", "model", "features", "ms"}));
    EXPECT_EQ(j["frame"].get<int>(), frame);
    EXPECT_EQ(j["model"].get<std::string>(), frame == 0 ? "none" : "homography");
    std::vector<std::string> ms_keys;
    for (const auto& [key, value] : j["ms"].items()) {
      ms_keys.push_back(key);
      EXPECT_TRUE(value.is_number());
    }
    EXPECT_EQ(ms_keys, (std::vector<std::string>{"detect", "track", "model", "total"}));
    int inliers = 0;
    std::set<std::uint64_t> fresh;
    for (const auto& f : j["features"]) {
      std::vector<std::string> fk;
      for (const auto& [key, value] : f.items())
        fk.push_back(key);
      EXPECT_EQ(fk, (std::vector<std::string>{"id", "u", "v", "inlier"}));
      const auto id = f["id"].get<std::uint64_t>();
      const double u = f["u"].get<double>();
      const double v = f["v"].get<double>();
      EXPECT_TRUE(u >= 0.0 && u < 720.0 && v >= 0.0 && v < 480.0);
      if (previous_new.contains(id)) {
        inliers += f["inlier"].get<bool>() ? 1 : 0;  // tracked into this frame
      } else {
        EXPECT_FALSE(f["inlier"].get<bool>());  // new: not tested yet
        fresh.insert(id);
      }
    }
    EXPECT_EQ(j["inliers"].get<int>(), inliers);
    if (frame > 0) {
      EXPECT_GE(inliers, 80);
    }
    EXPECT_EQ(fresh.size(), 100u);
    previous_new = fresh;
    ++frame;
  }
  EXPECT_EQ(frame, 6);
}

TEST_F(TrackCommand, SummaryAndOverlay) {
  const fs::path overlay = suite_dir / "overlay";
  const Output o = run("track " + (suite_dir / "seq").string() + " --overlay " + overlay.string() +
                       " --model auto");
  ASSERT_EQ(o.status, 0) << o.out;
  EXPECT_NE(o.out.find("frames 6"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("inliers per frame"), std::string::npos) << o.out;
  EXPECT_EQ(std::distance(fs::directory_iterator(overlay), fs::directory_iterator()), 6);
  const cv::Mat first = cv::imread((overlay / "frame_000000.png").string());
  EXPECT_EQ(first.cols, 720);
  EXPECT_EQ(first.channels(), 3);
}

TEST_F(TrackCommand, BadInputIsAClearError) {
  EXPECT_NE(run("track " + (suite_dir / "nothing_here").string()).status, 0);
  fs::create_directories(suite_dir / "empty");
  EXPECT_EQ(run("track " + (suite_dir / "empty").string()).status, 2);
  const fs::path calib = suite_dir / "calib.yaml";
  {
    cv::FileStorage fs_out(calib.string(), cv::FileStorage::WRITE);
    fs_out << "image_width" << 640 << "image_height" << 480 << "camera_matrix"
           << cv::Mat::eye(3, 3, CV_64F) * 300.0;
  }
  // The calibration is 640x480, the frames 720x480.
  EXPECT_EQ(run("track " + (suite_dir / "seq").string() + " --calib " + calib.string()).status, 2);
  EXPECT_EQ(run("track " + (suite_dir / "seq").string() + " --policy lazy").status, 2);
}

}  // namespace
