// The log and param client (drivers/radio/log_param_client, toc_cache) against the simulated
// Crazyflie's services (core/sim/log_param_service) behind an in-process link that loses a
// share of the packets each way: the TOC download with 20 % loss, the cache hit and a changed
// CRC forcing a fresh download, parameter reads and writes with the echo checked, read-only
// parameters refused before sending, log blocks with the firmware's errors, log data decoded.
#include "drivers/radio/log_param_client.hpp"

#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/proto/crtp/log.hpp"
#include "core/sim/log_param_service.hpp"
#include "drivers/platform/clock.hpp"
#include "drivers/radio/toc_cache.hpp"

using namespace fbpf::drivers::radio;
namespace crtp = fbpf::core::proto::crtp;
namespace sim = fbpf::core::sim;

namespace {

constexpr std::int64_t kMs = 1'000'000;

// A link to a LogParamService (UDP-like: no polling) that drops each uplink and each reply
// with probability `loss` (seeded, so a run is repeatable) and sends the log data that falls
// due while the host waits.
class LossyServiceLink : public Link {
 public:
  LossyServiceLink(sim::LogParamService& service, double loss, unsigned seed = 7)
      : service_(service), loss_(loss), rng_(seed) {
    counters_.connected = true;
  }

  Exchange exchange(const crtp::Packet& up, std::int64_t now_ns) override {
    ++counters_.sent;
    ++uplinks_;
    if (lose()) {
      ++lost_;
      return {};
    }
    ++delivered_;
    if (auto reply = service_.handle(up, now_ns - start_ns_)) {
      if (edit_reply) {
        edit_reply(*reply);
      }
      if (lose()) {
        ++lost_;
      } else {
        downlink_.push_back(*reply);
      }
    }
    return {};
  }

  bool receive(crtp::Packet& out, std::int64_t timeout_ns) override {
    std::array<crtp::Packet, sim::LogParamService::kMaxBlocks> data;
    const std::size_t n = service_.due(fbpf::drivers::platform::now_ns() - start_ns_, data);
    downlink_.insert(downlink_.end(), data.begin(), data.begin() + static_cast<std::ptrdiff_t>(n));
    if (downlink_.empty()) {
      fbpf::drivers::platform::sleep_for_ns(std::min<std::int64_t>(timeout_ns, kMs));
      return false;
    }
    out = downlink_.front();
    downlink_.pop_front();
    return true;
  }

  [[nodiscard]] bool needs_polling() const override { return false; }
  [[nodiscard]] const LinkCounters& counters() const override { return counters_; }

  [[nodiscard]] int uplinks() const { return uplinks_; }
  [[nodiscard]] int delivered() const { return delivered_; }
  [[nodiscard]] int lost() const { return lost_; }
  // Changes a reply on its way back (a corrupted echo).
  std::function<void(crtp::Packet&)> edit_reply;

 private:
  bool lose() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < loss_; }

  sim::LogParamService& service_;
  double loss_;
  std::mt19937 rng_;
  std::deque<crtp::Packet> downlink_;
  LinkCounters counters_;
  std::int64_t start_ns_ = fbpf::drivers::platform::now_ns();
  int uplinks_ = 0;
  int delivered_ = 0;
  int lost_ = 0;
};

LogParamOptions fast() {
  LogParamOptions o;
  o.request.timeout_ns = 300 * kMs;
  o.request.resend_period_ns = 5 * kMs;
  o.request.receive_wait_ns = kMs;
  return o;
}

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() /
              ("fbpf_toc_" + std::to_string(getpid()) + "_" + std::to_string(counter_++))) {
    std::filesystem::remove_all(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path path_;
};

void expect_toc_is(const crtp::Toc& toc, const std::vector<sim::SimLogVariable>& vars) {
  ASSERT_EQ(toc.size(), vars.size());
  for (std::size_t i = 0; i < vars.size(); ++i) {
    EXPECT_EQ(toc.entries()[i].id, i);
    EXPECT_EQ(toc.entries()[i].group, vars[i].group);
    EXPECT_EQ(toc.entries()[i].name, vars[i].name);
    EXPECT_EQ(crtp::log_type_from_byte(toc.entries()[i].type), vars[i].type);
  }
}

// A service with a loss-free link to it.
class LogParamClientRig : public ::testing::Test {
 protected:
  crtp::Toc fetch(crtp::Port port) {
    auto fetched = fetch_toc(link, port, nullptr, fast());
    EXPECT_TRUE(fetched) << fetched.error().message;
    return fetched ? fetched->toc : crtp::Toc{};
  }
  sim::LogParamService service;
  LossyServiceLink link{service, 0.0};
};

}  // namespace

TEST(LogParamClient, TocDownloadSurvivesTwentyPercentLoss) {
  sim::LogParamService service;
  LossyServiceLink link(service, 0.2);
  auto log = fetch_toc(link, crtp::Port::kLog, nullptr, fast());
  ASSERT_TRUE(log) << log.error().message;
  EXPECT_FALSE(log->from_cache);
  EXPECT_EQ(log->info.crc, service.log_crc());
  EXPECT_EQ(log->info.max_blocks, 16);
  EXPECT_EQ(log->info.max_ops, 128);
  expect_toc_is(log->toc, sim::crazyflie_log_variables());
  auto param = fetch_toc(link, crtp::Port::kParam, nullptr, fast());
  ASSERT_TRUE(param) << param.error().message;
  EXPECT_EQ(param->toc.size(), sim::crazyflie_params().size());
  ASSERT_NE(param->toc.find("locSrv.extPosStdDev"), nullptr);
  EXPECT_EQ(param->toc.find("stabilizer.estimator")->type, 0x28);  // uint8, core
  // The loss was real: packets went missing and were resent.
  EXPECT_GT(link.lost(), 5);
  EXPECT_GT(link.uplinks(), 2 + static_cast<int>(log->toc.size() + param->toc.size()));
}

TEST(LogParamClient, TotalLossFailsWithTheItemNamed) {
  sim::LogParamService service;
  LossyServiceLink link(service, 1.0);
  LogParamOptions o = fast();
  o.request.timeout_ns = 30 * kMs;
  auto log = fetch_toc(link, crtp::Port::kLog, nullptr, o);
  ASSERT_FALSE(log);
  EXPECT_EQ(log.error().message, "no reply to the log TOC info request");
}

TEST(LogParamClient, CacheHitThenAChangedCrcDownloadsAgain) {
  TempDir dir;
  const TocCache cache(dir.path());
  sim::LogParamService service;
  LossyServiceLink link(service, 0.0);
  auto first = fetch_toc(link, crtp::Port::kLog, &cache, fast());
  ASSERT_TRUE(first) << first.error().message;
  EXPECT_FALSE(first->from_cache);
  EXPECT_TRUE(std::filesystem::exists(cache.file(crtp::Port::kLog, service.log_crc())));
  // Second connection: only the info request goes out.
  const int before = link.delivered();
  auto second = fetch_toc(link, crtp::Port::kLog, &cache, fast());
  ASSERT_TRUE(second) << second.error().message;
  EXPECT_TRUE(second->from_cache);
  EXPECT_EQ(link.delivered() - before, 1);
  expect_toc_is(second->toc, sim::crazyflie_log_variables());
  // New firmware: one more variable, another CRC, a fresh download into a second file.
  auto vars = sim::crazyflie_log_variables();
  vars.push_back({"kalman", "stateX", crtp::LogType::kFloat, 0});
  sim::LogParamService updated(vars, sim::crazyflie_params());
  ASSERT_NE(updated.log_crc(), service.log_crc());
  LossyServiceLink link2(updated, 0.0);
  auto third = fetch_toc(link2, crtp::Port::kLog, &cache, fast());
  ASSERT_TRUE(third) << third.error().message;
  EXPECT_FALSE(third->from_cache);
  EXPECT_EQ(link2.delivered(), 1 + static_cast<int>(vars.size()));
  expect_toc_is(third->toc, vars);
  EXPECT_TRUE(std::filesystem::exists(cache.file(crtp::Port::kLog, updated.log_crc())));
}

TEST(LogParamClient, ACorruptCacheFileIsAMissAndIsReplaced) {
  TempDir dir;
  const TocCache cache(dir.path());
  sim::LogParamService service;
  const auto path = cache.file(crtp::Port::kParam, service.param_crc());
  std::filesystem::create_directories(path.parent_path());
  for (const char* junk :
       {"{not json", R"({"crc": 1, "entries": []})", R"({"crc": 0, "entries": [{"id": 3}]})"}) {
    std::ofstream(path) << junk;
    EXPECT_FALSE(cache.load(crtp::Port::kParam, service.param_crc())) << junk;
  }
  LossyServiceLink link(service, 0.0);
  auto fetched = fetch_toc(link, crtp::Port::kParam, &cache, fast());
  ASSERT_TRUE(fetched) << fetched.error().message;
  EXPECT_FALSE(fetched->from_cache);
  auto loaded = cache.load(crtp::Port::kParam, service.param_crc());
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->size(), sim::crazyflie_params().size());
  EXPECT_EQ(loaded->find("pm.lowVoltage")->type, fetched->toc.find("pm.lowVoltage")->type);
}

TEST(LogParamClient, DefaultCacheDirFollowsXdg) {
  const char* old_xdg = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old_xdg != nullptr ? old_xdg : "";
  setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(TocCache::default_dir(), std::filesystem::path("/tmp/xdg/fbpf/toc"));
  setenv("XDG_CACHE_HOME", "relative", 1);  // not absolute: ignored (XDG base dir spec)
  setenv("HOME", "/home/pilot", 1);
  EXPECT_EQ(TocCache::default_dir(), std::filesystem::path("/home/pilot/.cache/fbpf/toc"));
  if (old_xdg != nullptr) {
    setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  } else {
    unsetenv("XDG_CACHE_HOME");
  }
}

TEST(LogParamClient, ParamsReadWriteAndTheEcho) {
  sim::LogParamService service;
  LossyServiceLink link(service, 0.2);
  auto toc = fetch_toc(link, crtp::Port::kParam, nullptr, fast());
  ASSERT_TRUE(toc) << toc.error().message;
  auto stddev = find_param(toc->toc, "locSrv.extPosStdDev");
  ASSERT_TRUE(stddev) << stddev.error().message;
  auto value = read_param(link, *stddev, fast());
  ASSERT_TRUE(value) << value.error().message;
  EXPECT_FLOAT_EQ(static_cast<float>(crtp::param_value_as_double(*value)), 0.01F);
  auto written = write_param(link, *stddev, 0.002, fast());
  ASSERT_TRUE(written) << written.error().message;
  EXPECT_FLOAT_EQ(static_cast<float>(*service.param("locSrv.extPosStdDev")), 0.002F);
  auto estimator = find_param(toc->toc, "stabilizer.estimator");
  ASSERT_TRUE(estimator);
  ASSERT_TRUE(write_param(link, *estimator, 2, fast()));
  EXPECT_EQ(*service.param("stabilizer.estimator"), 2);
  EXPECT_EQ(crtp::param_value_as_double(*read_param(link, *estimator, fast())), 2);
  // A value the type cannot hold, an unknown name.
  EXPECT_FALSE(write_param(link, *estimator, 300, fast()));
  EXPECT_EQ(find_param(toc->toc, "stabilizer.estimatr").error().message,
            "no parameter stabilizer.estimatr in the TOC");
}

TEST_F(LogParamClientRig, ReadOnlyParamsAreRefusedBeforeSending) {
  const crtp::Toc toc = fetch(crtp::Port::kParam);
  auto revision = find_param(toc, "firmware.revision0");
  ASSERT_TRUE(revision);
  EXPECT_TRUE(revision->type.read_only);
  const int before = link.uplinks();
  auto refused = write_param(link, *revision, 1, fast());
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().message, "firmware.revision0 is read-only");
  EXPECT_EQ(link.uplinks(), before);
  EXPECT_TRUE(read_param(link, *revision, fast()));  // reading is fine
}

TEST_F(LogParamClientRig, AnEchoMismatchIsReported) {
  const crtp::Toc toc = fetch(crtp::Port::kParam);
  auto stddev = find_param(toc, "locSrv.extQuatStdDev");
  ASSERT_TRUE(stddev);
  link.edit_reply = [](crtp::Packet& p) {
    if (p.is(crtp::Port::kParam, crtp::kParamWriteChannel) && p.size > 2) {
      p.data[p.size - 1] ^= 0x01;  // one bit of the value flipped on the way back
    }
  };
  auto written = write_param(link, *stddev, 0.01, fast());
  ASSERT_FALSE(written);
  EXPECT_EQ(written.error().message,
            "writing locSrv.extQuatStdDev: the echo does not match the value sent");
}

TEST(LogParamClient, LogBlocksStreamAndTheFirmwaresErrorsAreNamed) {
  sim::LogParamService service;
  LossyServiceLink link(service, 0.1);
  auto toc = fetch_toc(link, crtp::Port::kLog, nullptr, fast());
  ASSERT_TRUE(toc) << toc.error().message;
  const std::vector<std::string> names = {"pm.vbat", "pm.state", "stateEstimate.z",
                                          "supervisor.info"};
  auto block = make_log_block(toc->toc, 1, names);
  ASSERT_TRUE(block) << block.error().message;
  service.set_log("pm.vbat", 3.7);
  service.set_log("pm.state", 3);  // low power
  service.set_log("stateEstimate.z", 0.5);
  service.set_log("supervisor.info", 0x1B);
  ASSERT_TRUE(create_log_block(link, *block, fast()));
  ASSERT_TRUE(start_log_block(link, 1, 20, fast()));
  // A second create of block 1: EEXIST with its meaning.
  auto again = create_log_block(link, *block, fast());
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().message,
            "log create of block 1 refused: EEXIST: a log block with this id exists already");
  auto unknown = start_log_block(link, 9, 20, fast());
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().message,
            "log start of block 9 refused: ENOENT: no such log block or variable id");
  // Data: a few packets, each decoding to the values set, timestamps 20 ms apart or more.
  crtp::LogTimestampUnwrapper unwrap;
  std::vector<std::int64_t> stamps;
  const std::int64_t until = fbpf::drivers::platform::now_ns() + 2000 * kMs;
  while (stamps.size() < 5 && fbpf::drivers::platform::now_ns() < until) {
    crtp::Packet p;
    if (!link.receive(p, kMs)) {
      continue;
    }
    const auto data = crtp::decode_log_data(p);
    if (!data || data->block != 1) {
      continue;
    }
    std::array<double, 4> v{};
    ASSERT_TRUE(crtp::decode_log_values(*data, block->types, v));
    EXPECT_FLOAT_EQ(static_cast<float>(v[0]), 3.7F);
    EXPECT_EQ(v[1], 3);
    EXPECT_FLOAT_EQ(static_cast<float>(v[2]), 0.5F);
    EXPECT_EQ(v[3], 0x1B);
    stamps.push_back(unwrap.unwrap(data->timestamp_ms));
  }
  ASSERT_EQ(stamps.size(), 5u);
  for (std::size_t i = 1; i < stamps.size(); ++i) {
    EXPECT_GE(stamps[i] - stamps[i - 1], 20);
  }
  ASSERT_TRUE(stop_log_block(link, 1, fast()));
  ASSERT_TRUE(delete_log_block(link, 1, fast()));
  EXPECT_EQ(service.active_blocks(), 0u);
  // Too many bytes for one block is refused before sending.
  std::vector<std::string> seven(7, "stateEstimate.x");
  EXPECT_EQ(make_log_block(toc->toc, 2, seven).error().message,
            "the variables take 28 bytes; one log block carries 26");
  EXPECT_EQ(make_log_block(toc->toc, 2, std::vector<std::string>{"pm.vbatt"}).error().message,
            "no log variable pm.vbatt in the TOC");
}

TEST_F(LogParamClientRig, SeventeenBlocksRunOutOfMemoryAndResetFreesThem) {
  const crtp::Toc toc = fetch(crtp::Port::kLog);
  for (std::uint8_t id = 0; id < 16; ++id) {
    auto block = make_log_block(toc, id, std::vector<std::string>{"pm.vbat"});
    ASSERT_TRUE(create_log_block(link, *block, fast())) << int{id};
  }
  auto block = make_log_block(toc, 16, std::vector<std::string>{"pm.vbat"});
  auto full = create_log_block(link, *block, fast());
  ASSERT_FALSE(full);
  EXPECT_EQ(full.error().message,
            "log create of block 16 refused: ENOMEM: no free log block or variable slot on the "
            "Crazyflie");
  ASSERT_TRUE(reset_log(link, fast()));
  EXPECT_EQ(service.active_blocks(), 0u);
  EXPECT_TRUE(create_log_block(link, *block, fast()));
}
