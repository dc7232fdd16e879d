// The README's tool sections against the tools: every command line they show (an indented line
// starting with `fbpf`) is run here as written, in a scratch folder holding the files it names
// (an image, a feature list, a capture, a clip, a calibration, a bad configuration), and must
// behave as the README says. A line the README gains or changes without this test knowing it
// fails the test, so the README cannot drift from the tools.
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "core/proto/natnet/encode.hpp"
#include "tests/support/pcap_writer.hpp"
#include "tests/support/run_command.hpp"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The sections whose command lines are the tools' (the quick start, the service and the journal
// are run by `make demo`, test_install and test_fbpfd_journal).
const std::set<std::string> kToolSections = {
    "## The potential field, precisely",
    "## Motion capture (OptiTrack Motive, NatNet)",
    "## The vision front end",
    "## Device access (udev rules)",
    "## Configuration",
    "## Cameras",
};

struct ReadmeLine {
  std::string command;   // as written, without the comment and a trailing '&'
  std::string expected;  // the README's next line, for a `$ command` block
  bool background = false;
};

std::string trim(std::string s) {
  const auto first = s.find_first_not_of(' ');
  const auto last = s.find_last_not_of(' ');
  return first == std::string::npos ? "" : s.substr(first, last - first + 1);
}

// The command lines of the tool sections: indented code lines that start with `fbpf ` (or
// `$ fbpf `, whose next line is the output).
std::vector<ReadmeLine> readme_lines() {
  std::ifstream file(fs::path(FBPF_SOURCE_DIR) / "README.md");
  std::vector<std::string> lines;
  for (std::string line; std::getline(file, line);) {
    lines.push_back(line);
  }
  std::vector<ReadmeLine> out;
  std::string section;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& line = lines[i];
    if (line.rfind("## ", 0) == 0) {
      section = line;
      continue;
    }
    if (kToolSections.count(section) == 0 || line.rfind("    ", 0) != 0) {
      continue;
    }
    if (i > 0 && trim(lines[i - 1]).rfind("$ ", 0) == 0) {
      continue;  // the output of the `$ command` above
    }
    std::string text = trim(line);
    ReadmeLine entry;
    if (text.rfind("$ ", 0) == 0) {
      text = text.substr(2);
      entry.expected = i + 1 < lines.size() ? trim(lines[i + 1]) : "";
    }
    if (text.rfind("fbpf ", 0) != 0) {
      continue;
    }
    // A comment starts at "  #" (the URIs and options hold no such run).
    if (const auto hash = text.find("  #"); hash != std::string::npos) {
      text = trim(text.substr(0, hash));
    }
    if (!text.empty() && text.back() == '&') {
      entry.background = true;
      text = trim(text.substr(0, text.size() - 1));
    }
    entry.command = text;
    out.push_back(entry);
  }
  return out;
}

// A scratch folder the commands run in, removed at the end.
class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("fbpf-readme-" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "frames");
  }
  ~Scratch() { fs::remove_all(dir_); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  [[nodiscard]] const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

// A textured floor, as the downward camera sees one: blurred noise, moving right by
// `shift_px` per frame.
cv::Mat floor_frame(int shift_px) {
  static const cv::Mat texture = [] {
    cv::Mat noise(480, 800, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
    cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
    return noise;
  }();
  return texture(cv::Rect(shift_px, 0, 720, 480)).clone();
}

// The files the README's lines name, in the scratch folder.
void write_inputs(const fs::path& dir) {
  ASSERT_TRUE(cv::imwrite((dir / "IMAGE").string() + ".png", floor_frame(0)));
  fs::rename(dir / "IMAGE.png", dir / "IMAGE");  // the README's placeholder, as a file name
  std::ofstream(dir / "f.csv") << "u,v,inlier\n100,100,1\n500,300,1\n600,50,0\n";
  for (int i = 0; i < 5; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", i);
    ASSERT_TRUE(cv::imwrite((dir / "frames" / name).string(), floor_frame(2 * i)));
  }
  cv::VideoWriter clip((dir / "clip.mp4").string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                       30.0, cv::Size(720, 480), false);
  ASSERT_TRUE(clip.isOpened()) << "OpenCV cannot write MPEG-4 here";
  for (int i = 0; i < 20; ++i) {
    clip.write(floor_frame(i));
  }
  clip.release();
  // An OpenCV pinhole calibration of the clip's size.
  std::ofstream(dir / "camera.yaml") << "%YAML:1.0\n---\nimage_width: 720\nimage_height: 480\n"
                                        "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n"
                                        "  dt: d\n  data: [ 400., 0., 360., 0., 400., 240., 0., "
                                        "0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n"
                                        "  rows: 1\n  cols: 5\n  dt: d\n  data: [ 0., 0., 0., "
                                        "0., 0. ]\n";
  // The README's misspelt key on line 3.
  std::ofstream(dir / "bad.toml") << "# a typo\n[fbpf]\nlamda = 0.3\n";
  // A capture of Motive's traffic: its server info, then a frame above the MTU (fragments).
  namespace proto = fbpf::core::proto::natnet;
  proto::Datagram info;
  proto::ServerInfo server;
  server.app_name = "Motive";
  server.natnet_version = proto::Version{4, 2, 0, 0};
  ASSERT_TRUE(proto::encode_server_info(info, server));
  proto::FrameOfData frame;
  frame.frame_number = 77;
  for (int i = 0; i < 150; ++i) {
    frame.labeled_markers.push_back(proto::LabeledMarker{});
  }
  proto::Datagram frame_bytes;
  ASSERT_TRUE(proto::encode_frame(frame_bytes, server.natnet_version, frame));
  std::vector<fbpf::test::Bytes> packets =
      fbpf::test::fragment(1, fbpf::test::udp_datagram(1510, 50000, info));
  for (auto& p : fbpf::test::fragment(2, fbpf::test::udp_datagram(1510, 1511, frame_bytes))) {
    packets.push_back(p);
  }
  ASSERT_TRUE(fbpf::test::write_pcap((dir / "capture.pcapng").string(), packets));
}

struct Outcome {
  int status = -1;
  std::string out;  // stdout and stderr
};

Outcome run_in(const fs::path& dir, const std::string& command) {
  const std::string tool = std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf";
  Outcome r;
  r.out = fbpf::test::run_command(
      "cd '" + dir.string() + "' && '" + tool + "'" + command.substr(std::string("fbpf").size()),
      r.status, true);
  return r;
}

int count_json_lines(const std::string& out) {
  std::istringstream in(out);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    n += !line.empty() && line[0] == '{' && json::accept(line) ? 1 : 0;
  }
  return n;
}

// What each line must do here, a machine without a Crazyradio or a capture card: the line as
// the README writes it, and the check of its run.
using Check = std::function<void(const Outcome&, const fs::path&)>;

void ok(const Outcome& r) {
  EXPECT_EQ(r.status, 0) << r.out;
}

// No device: exit 1 and a message saying what is missing (0 where the device is there).
Check without_device(const std::string& missing) {
  return [missing](const Outcome& r, const fs::path&) {
    if (r.status == 0) {
      return;  // the device is there
    }
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find(missing), std::string::npos) << r.out;
  };
}

const std::map<std::string, Check>& checks() {
  static const std::map<std::string, Check> table = {
      {"fbpf field IMAGE --goal-deg 35 -o fig3.png",
       [](const Outcome& r, const fs::path& dir) {
         ok(r);
         EXPECT_FALSE(cv::imread((dir / "fig3.png").string()).empty());
       }},
      {"fbpf field --synthetic --goal-deg 35 --lambda 0.1 --theta-cs-deg 10 -o fig3.png",
       [](const Outcome& r, const fs::path&) { ok(r); }},
      {"fbpf field IMAGE --goal-deg 35 --features f.csv --json",
       [](const Outcome& r, const fs::path&) {
         ok(r);
         const json j = json::parse(r.out.substr(r.out.find('{')));
         for (const char* key :
              {"pc", "goal_image", "theta_cs_rad", "charges", "force", "v_f", "v", "field_map"}) {
           EXPECT_TRUE(j.contains(key)) << key;
         }
         EXPECT_EQ(j["charges"].size(), 2U) << "the outlier is not charged";
       }},
      {"fbpf natnet decode capture.pcapng --json",
       [](const Outcome& r, const fs::path&) {
         ok(r);
         EXPECT_EQ(count_json_lines(r.out), 2) << r.out;
         EXPECT_NE(r.out.find("\"frame\":77"), std::string::npos) << r.out;
       }},
      {"fbpf natnet serve --count 1200", [](const Outcome&, const fs::path&) {}},
      {"fbpf natnet listen \"natnet://127.0.0.1?local=127.0.0.1&body=Crazyflie\" --json "
       "--count 5",
       [](const Outcome& r, const fs::path&) {
         ok(r);
         EXPECT_EQ(count_json_lines(r.out), 5) << r.out;
       }},
      {"fbpf track clip.mp4 --calib camera.yaml",
       [](const Outcome& r, const fs::path&) {
         ok(r);
         EXPECT_NE(r.out.find("inliers"), std::string::npos) << r.out;
       }},
      {"fbpf track frames/ --json",
       [](const Outcome& r, const fs::path&) {
         ok(r);
         EXPECT_EQ(count_json_lines(r.out), 5) << r.out;
       }},
      {"fbpf track clip.mp4 --field even --overlay out.avi",
       [](const Outcome& r, const fs::path& dir) {
         ok(r);
         EXPECT_TRUE(fs::exists(dir / "out.avi"));
       }},
      {"fbpf radio version radio://0/80/2M/E7E7E7E7E7", without_device("Crazyradio")},
      {"fbpf radio ping radio://0/80/2M/E7E7E7E7E7 --count 20", without_device("Crazyradio")},
      {"fbpf radio setpoint radio://0/80/2M/E7E7E7E7E7 --roll 0 --pitch 0 --yawrate 0 --thrust 0 "
       "--duration 2",
       without_device("Crazyradio")},
      {"fbpf radio log radio://0/80/2M/E7E7E7E7E7 pm.vbat pm.state stateEstimate.z --period-ms "
       "100 [--json]",
       without_device("Crazyradio")},
      {"fbpf radio param list radio://0/80/2M/E7E7E7E7E7", without_device("Crazyradio")},
      {"fbpf field --synthetic --goal-deg 0 --json --config bad.toml",
       [](const Outcome& r, const fs::path&) {
         EXPECT_EQ(r.status, 2) << r.out;  // the README's next line is checked by the caller
       }},
      {"fbpf camera probe v4l2:///dev/video0", without_device("no /dev/video0")},
      {"fbpf camera record v4l2:///dev/video0 --frames 300 --out run1",
       without_device("/dev/video0")},
  };
  return table;
}

TEST(Readme, EveryToolCommandLineRunsAsTheReadmeSays) {
  const std::vector<ReadmeLine> lines = readme_lines();
  ASSERT_FALSE(lines.empty()) << "no command lines found in the README's tool sections";
  std::set<std::string> seen;
  for (const ReadmeLine& line : lines) {
    seen.insert(line.command);
    EXPECT_EQ(checks().count(line.command), 1U)
        << "the README shows a command line this test does not run: " << line.command;
  }
  for (const auto& [command, check] : checks()) {
    EXPECT_EQ(seen.count(command), 1U) << "no longer in the README: " << command;
  }

  const Scratch scratch;
  write_inputs(scratch.dir());
  if (HasFatalFailure()) {
    return;
  }
  pid_t background = -1;
  for (const ReadmeLine& line : lines) {
    const auto check = checks().find(line.command);
    if (check == checks().end()) {
      continue;
    }
    SCOPED_TRACE(line.command);
    if (line.background) {
      // Started as the README's '&' does; stopped after the lines that use it.
      const std::string tool = std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf";
      background = fork();
      ASSERT_GE(background, 0);
      if (background == 0) {
        ::chdir(scratch.dir().c_str());
        const std::string args = line.command.substr(std::string("fbpf ").size());
        ::execl("/bin/sh", "sh", "-c", ("exec '" + tool + "' " + args + " 2>/dev/null").c_str(),
                static_cast<char*>(nullptr));
        ::_exit(127);
      }
      continue;
    }
    // The README's "[--json]" is optional: run as written without it.
    std::string command = line.command;
    if (const auto at = command.find(" [--json]"); at != std::string::npos) {
      command.erase(at, std::string(" [--json]").size());
    }
    const Outcome r = run_in(scratch.dir(), command);
    check->second(r, scratch.dir());
    EXPECT_EQ(r.out.find('\r'), std::string::npos) << "progress drawn on a pipe:\n" << r.out;
    if (!line.expected.empty()) {
      EXPECT_NE(r.out.find(line.expected), std::string::npos)
          << "the README says it prints \"" << line.expected << "\"; it printed:\n"
          << r.out;
    }
  }
  if (background > 0) {
    ::kill(background, SIGINT);
    int status = 0;
    EXPECT_EQ(::waitpid(background, &status, 0), background);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "natnet serve ended badly";
  }
}

}  // namespace
