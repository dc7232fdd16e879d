// `fbpf field` end to end: the JSON it prints agrees with the paper's equations, recomputed
// here independently (bearings by atan2 instead of arccos), to 1e-9 on random feature sets;
// bad input gets a clear error and a non-zero exit.
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "drivers/platform/read_file.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-9;

struct CliRun {
  int status = -1;
  std::string out;
};

// Per-process scratch files: CTest runs the tests of this file in parallel.
fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / ("fbpf_field_" + std::to_string(getpid()) + "_" + name);
}

CliRun run(const std::string& args) {
  const std::string cmd = std::string(FBPF_BINARY_DIR) + "/daemon/fbpf/fbpf " + args + " 2>" +
                          scratch("stderr.txt").string();
  CliRun r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) {
    return r;
  }
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) {
    r.out += buf.data();
  }
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string last_stderr() {
  auto text = fbpf::drivers::platform::read_file(scratch("stderr.txt"), 1 << 20);
  return text ? *text : text.error().message;
}

struct Params {
  double lambda, theta_cs_deg, r, s;
  double pc_u, pc_v;
  double goal_deg;
  double repulsive;
};

struct Feature {
  double u, v;
  bool inlier;
};

// The equations written out once more, from the paper, independently of core/fbpf.
struct Expected {
  double theta_cs;
  std::vector<std::array<double, 6>> charges;  // u, v, theta, q, d, fx, (fy below)
  std::vector<double> fy;
  double force[2];
  bool has_vf;
  double vf[2];
  double v[2];
  double goal[2];
};

Expected equations(const Params& p, const std::vector<Feature>& features) {
  Expected e{};
  const double a = p.goal_deg * kPi / 180.0;
  e.goal[0] = std::cos(a);
  e.goal[1] = -std::sin(a);
  e.theta_cs = kPi - (p.theta_cs_deg * kPi / 180.0) / 2.0;
  for (const auto& f : features) {
    if (!f.inlier && p.repulsive == 0.0) {
      continue;
    }
    const double du = f.u - p.pc_u;
    const double dv = f.v - p.pc_v;
    const double d = std::hypot(du, dv);
    const double cross = du * e.goal[1] - dv * e.goal[0];
    const double theta =
        d > 0.0 ? std::atan2(std::abs(cross), du * e.goal[0] + dv * e.goal[1]) : 0.0;
    double q = 0.0;
    if (f.inlier) {
      q = theta <= e.theta_cs ? 1.0 - theta / e.theta_cs : 0.0;
    } else {
      q = -p.repulsive;
    }
    double fx = 0.0;
    double fy = 0.0;
    if (d >= p.r && d > 0.0) {
      const double k = d <= p.r + p.s ? (d - p.r) / p.s : 1.0;
      fx = k * q * du / d;
      fy = k * q * dv / d;
    }
    e.charges.push_back({f.u, f.v, theta, q, d, fx});
    e.fy.push_back(fy);
    e.force[0] += fx;
    e.force[1] += fy;
  }
  const double n = std::hypot(e.force[0], e.force[1]);
  e.has_vf = n > 0.0;
  if (e.has_vf) {
    e.vf[0] = e.force[0] / n;
    e.vf[1] = e.force[1] / n;
    e.v[0] = p.lambda * e.goal[0] + (1.0 - p.lambda) * e.vf[0];
    e.v[1] = p.lambda * e.goal[1] + (1.0 - p.lambda) * e.vf[1];
  } else {
    e.v[0] = e.goal[0];
    e.v[1] = e.goal[1];
  }
  return e;
}

std::string args_for(const Params& p, const fs::path& csv) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "field --synthetic --json --features %s --goal-deg %.17g --lambda %.17g "
                "--theta-cs-deg %.17g --r %.17g --s %.17g --pc %.17g,%.17g --repulsive %.17g",
                csv.c_str(), p.goal_deg, p.lambda, p.theta_cs_deg, p.r, p.s, p.pc_u, p.pc_v,
                p.repulsive);
  return buf;
}

TEST(FieldCli, JsonAgreesWithTheEquations) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 720.0);
  std::uniform_real_distribution<double> v(0.0, 480.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const fs::path csv = scratch("features.csv");
  for (int trial = 0; trial < 12; ++trial) {
    Params p{.lambda = unit(rng),
             .theta_cs_deg = 1.0 + 358.0 * unit(rng),
             .r = 100.0 * unit(rng),
             .s = 1.0 + 300.0 * unit(rng),
             .pc_u = u(rng),
             .pc_v = v(rng),
             .goal_deg = 360.0 * unit(rng) - 180.0,
             .repulsive = trial % 3 == 0 ? unit(rng) : 0.0};
    if (trial == 1) {
      p = {0.1, 10.0, 50.0, 150.0, 360.0, 240.0, 35.0, 0.0};  // the paper's Fig. 3
    }
    std::vector<Feature> features;
    const int n = trial == 2 ? 0 : 1 + static_cast<int>(150 * unit(rng));
    features.reserve(static_cast<std::size_t>(n) + 1);
    for (int i = 0; i < n; ++i) {
      features.push_back({u(rng), v(rng), unit(rng) > 0.2});
    }
    if (trial == 3) {
      features.push_back({p.pc_u, p.pc_v, true});  // exactly at p_c
    }
    {
      std::ofstream out(csv);
      out.precision(17);
      out << "u,v,inlier\n";
      for (const auto& f : features) {
        out << f.u << ',' << f.v << ',' << (f.inlier ? 1 : 0) << '\n';
      }
    }
    const CliRun r = run(args_for(p, csv));
    ASSERT_EQ(r.status, 0) << last_stderr();
    const auto j = nlohmann::json::parse(r.out);
    const Expected e = equations(p, features);
    SCOPED_TRACE("trial " + std::to_string(trial));
    EXPECT_NEAR(j["pc"][0].get<double>(), p.pc_u, kTol);
    EXPECT_NEAR(j["pc"][1].get<double>(), p.pc_v, kTol);
    EXPECT_NEAR(j["goal_image"][0].get<double>(), e.goal[0], kTol);
    EXPECT_NEAR(j["goal_image"][1].get<double>(), e.goal[1], kTol);
    EXPECT_NEAR(j["theta_cs_rad"].get<double>(), e.theta_cs, kTol);
    ASSERT_EQ(j["charges"].size(), e.charges.size());
    for (std::size_t i = 0; i < e.charges.size(); ++i) {
      const auto& c = j["charges"][i];
      EXPECT_NEAR(c["u"].get<double>(), e.charges[i][0], kTol);
      EXPECT_NEAR(c["v"].get<double>(), e.charges[i][1], kTol);
      EXPECT_NEAR(c["theta_rad"].get<double>(), e.charges[i][2], kTol) << i;
      EXPECT_NEAR(c["q"].get<double>(), e.charges[i][3], kTol) << i;
      EXPECT_NEAR(c["d_px"].get<double>(), e.charges[i][4], kTol) << i;
      EXPECT_NEAR(c["f"][0].get<double>(), e.charges[i][5], kTol) << i;
      EXPECT_NEAR(c["f"][1].get<double>(), e.fy[i], kTol) << i;
    }
    EXPECT_NEAR(j["force"][0].get<double>(), e.force[0], kTol);
    EXPECT_NEAR(j["force"][1].get<double>(), e.force[1], kTol);
    ASSERT_EQ(!j["v_f"].is_null(), e.has_vf);
    if (e.has_vf) {
      EXPECT_NEAR(j["v_f"][0].get<double>(), e.vf[0], kTol);
      EXPECT_NEAR(j["v_f"][1].get<double>(), e.vf[1], kTol);
    }
    EXPECT_NEAR(j["v"][0].get<double>(), e.v[0], kTol);
    EXPECT_NEAR(j["v"][1].get<double>(), e.v[1], kTol);
  }
}

TEST(FieldCli, RendersTheFigure) {
  const fs::path png = scratch("fig3.png");
  fs::remove(png);
  const CliRun r =
      run("field --synthetic --goal-deg 35 --lambda 0.1 --theta-cs-deg 10 -o " + png.string());
  ASSERT_EQ(r.status, 0) << last_stderr();
  EXPECT_NE(r.out.find("figure: " + png.string()), std::string::npos);
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 100000U);  // four 720×480 panels, not an empty image
}

TEST(FieldCli, BadInputGetsAClearError) {
  const fs::path csv = scratch("bad.csv");
  {
    std::ofstream out(csv);
    out << "10,20\n30,forty\n";
  }
  auto expect_error = [](const std::string& args, const std::string& needle) {
    const CliRun r = run(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(last_stderr().find(needle), std::string::npos) << args << "\n" << last_stderr();
  };
  expect_error("field --synthetic --json --goal-deg 0 --features " + csv.string(),
               csv.string() + ":2: expected u,v");
  expect_error("field --synthetic --json --goal-deg 0 --lambda 1.5", "lambda: 1.5 is out of range");
  expect_error("field --synthetic --json --goal-deg 0 --theta-cs-deg 0", "theta_cs_deg");
  expect_error("field --synthetic --json --goal-deg 0 --s 0", "s_px");
  expect_error("field --synthetic --json --goal-deg 0 --pc 1", "--pc");
  expect_error("field /nonexistent.png --json --goal-deg 0", "nonexistent");
  expect_error("field --synthetic --goal-deg 0", "nothing to do");
  expect_error("field --json --goal-deg 0", "IMAGE");
}

TEST(FieldCli, ConfigFileSetsDefaultsAndFlagsOverrideIt) {
  const fs::path cfg = scratch("cfg.toml");
  const fs::path csv = scratch("one.csv");
  {
    std::ofstream out(cfg);
    out << "[fbpf]\nlambda = 0.2\nr_px = 0\n";
    std::ofstream f(csv);
    f << "460,240,1\n";
  }
  const std::string base = "field --synthetic --json --goal-deg 90 --pc 360,240 --config " +
                           cfg.string() + " --features " + csv.string();
  // Feature to the right (v_f = +u), goal up (−v): v = λ·(0,−1) + (1−λ)·(1,0).
  auto j = nlohmann::json::parse(run(base).out);
  EXPECT_NEAR(j["v"][0].get<double>(), 0.8, kTol);
  EXPECT_NEAR(j["v"][1].get<double>(), -0.2, kTol);
  j = nlohmann::json::parse(run(base + " --lambda 0.7").out);
  EXPECT_NEAR(j["v"][0].get<double>(), 0.3, kTol);
  {
    std::ofstream out(cfg);
    out << "[fbpf]\nlamdba = 0.2\n";
  }
  const CliRun bad = run(base);
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(last_stderr().find(cfg.string() + ":2: fbpf.lamdba: unknown key"), std::string::npos)
      << last_stderr();
}

// Panel (c)'s data (issue 19, point 6): --json carries the field map, one cell per grid point,
// each the field evaluated with p_c there (as --pc gives it).
TEST(FieldCli, JsonHasTheFieldMapOfPanelC) {
  const fs::path csv = scratch("map.csv");
  std::ofstream(csv) << "460,240,1\n100,400,1\n600,60,0\n";
  const std::string base =
      "field --synthetic --json --goal-deg 30 --map-step 40 --features " + csv.string();
  const CliRun r = run(base);
  ASSERT_EQ(r.status, 0) << last_stderr();
  const auto j = nlohmann::json::parse(r.out);
  const auto& map = j["field_map"];
  EXPECT_EQ(map["step_px"], 40);
  EXPECT_EQ(map["columns"], 18);  // 720 / 40
  EXPECT_EQ(map["rows"], 12);     // 480 / 40
  ASSERT_EQ(map["cells"].size(), 18U * 12U);
  int goal_friendly = 0;
  for (const auto& cell : map["cells"]) {
    goal_friendly += cell["goal_friendly"].get<bool>() ? 1 : 0;
  }
  EXPECT_GT(goal_friendly, 0);
  EXPECT_LT(goal_friendly, 18 * 12) << "the features win somewhere";
  for (const std::size_t index : {std::size_t{0}, std::size_t{100}, std::size_t{215}}) {
    const auto& cell = map["cells"][index];
    const double u = cell["pc"][0].get<double>();
    const double v = cell["pc"][1].get<double>();
    const auto at = nlohmann::json::parse(
        run(base + " --pc " + std::to_string(u) + "," + std::to_string(v)).out);
    EXPECT_NEAR(cell["v"][0].get<double>(), at["v"][0].get<double>(), kTol) << index;
    EXPECT_NEAR(cell["v"][1].get<double>(), at["v"][1].get<double>(), kTol) << index;
    EXPECT_NEAR(cell["force"][0].get<double>(), at["force"][0].get<double>(), 1e-6) << index;
  }
}

// The features are the flight tracker's (issue 19, point 6): its [vision] count and its absolute
// strength floor apply, which OpenCV's goodFeaturesToTrack alone has not.
TEST(FieldCli, DetectsWithTheFlightTrackersDetectorAndFloor) {
  const fs::path cfg = scratch("vision.toml");
  const auto charges = [&](const std::string& vision) {
    std::ofstream(cfg) << "[vision]\n" << vision;
    const CliRun r = run("field --synthetic --json --goal-deg 0 --config " + cfg.string());
    EXPECT_EQ(r.status, 0) << last_stderr();
    return r.status == 0 ? nlohmann::json::parse(r.out)["charges"].size() : 0U;
  };
  const std::size_t plenty = charges("max_features = 100\n");
  EXPECT_GT(plenty, 20U);
  EXPECT_EQ(charges("max_features = 7\npersistent_min_tracks = 7\n"), 7U);
  EXPECT_EQ(charges("min_eigen_floor = 1e6\n"), 0U) << "nothing above the absolute floor";
  EXPECT_LT(charges("min_distance_px = 150\n"), plenty);
}

}  // namespace
