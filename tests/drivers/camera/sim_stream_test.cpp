// sim://: the sender class against the SimCamera receiver, over a real UNIX socket.
#include "drivers/camera/sim_stream.hpp"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "drivers/camera/open_camera.hpp"
#include "drivers/camera/sim_camera.hpp"
#include "drivers/camera/sim_stream_sender.hpp"

namespace fbpf::drivers::camera {
namespace {

constexpr std::int64_t kTimeoutNs = 2'000'000'000;
constexpr int kW = 64;
constexpr int kH = 48;

std::string socket_path(const char* tag) {
  return (std::filesystem::temp_directory_path() /
          ("fbpf-cam-" + std::string(tag) + "-" + std::to_string(::getpid()) + ".sock"))
      .string();
}

std::uint8_t pixel(int x, int y, std::uint64_t sequence) {
  return static_cast<std::uint8_t>(static_cast<std::uint64_t>(x + y) + 5 * sequence);
}

std::vector<std::uint8_t> frame_for(std::uint64_t sequence, int stride = kW) {
  std::vector<std::uint8_t> f(static_cast<std::size_t>(stride * kH), 0xEE);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      f[static_cast<std::size_t>(y * stride + x)] = pixel(x, y, sequence);
    }
  }
  return f;
}

bool matches(const FrameView& v, std::uint64_t sequence) {
  for (int y = 0; y < v.height_px; ++y) {
    for (int x = 0; x < v.width_px; ++x) {
      if (v.luma[y * v.stride_bytes + x] != pixel(x, y, sequence)) {
        return false;
      }
    }
  }
  return true;
}

// A sender on a fresh socket and a sim:// camera started against it.
struct Connected {
  std::unique_ptr<SimFrameSender> sender;
  std::unique_ptr<Camera> camera;
};

void open_connected(const char* tag, Connected& out) {
  const std::string path = socket_path(tag);
  auto sender = SimFrameSender::listen(path, {.width_px = kW, .height_px = kH});
  ASSERT_TRUE(sender) << sender.error().message;
  auto camera = open_camera("sim://" + path);
  ASSERT_TRUE(camera);
  // start() needs the sender's announcement: accept from another thread while it waits.
  std::thread accept([&] { (*sender)->wait_for_client(2000); });
  auto started = (*camera)->start();
  accept.join();
  ASSERT_TRUE(started) << started.error().message;
  out.sender = std::move(*sender);
  out.camera = std::move(*camera);
}

TEST(SimStream, HeaderRoundTripsAndEveryBadFieldIsRejected) {
  const sim_stream::Header h{.kind = sim_stream::Kind::kFrame,
                             .width_px = 720,
                             .height_px = 480,
                             .stride_bytes = 720,
                             .field = Field::kTop,
                             .t_ns = 123456789,
                             .sequence = 42,
                             .payload_bytes = 720 * 480};
  std::uint8_t raw[sim_stream::kHeaderBytes];
  sim_stream::encode(h, raw);
  sim_stream::Header back;
  ASSERT_EQ(sim_stream::decode(raw, sizeof raw, back), sim_stream::DecodeError::kOk);
  EXPECT_EQ(back.t_ns, h.t_ns);
  EXPECT_EQ(back.sequence, 42U);
  EXPECT_EQ(back.field, Field::kTop);
  EXPECT_EQ(sim_stream::decode(raw, 47, back), sim_stream::DecodeError::kShort);
  // Flip each byte in turn: a decoded header is either rejected or still self-consistent.
  for (std::size_t i = 0; i < sizeof raw; ++i) {
    std::uint8_t bad[sim_stream::kHeaderBytes];
    std::copy(std::begin(raw), std::end(raw), bad);
    bad[i] ^= 0x5A;
    sim_stream::Header out;
    if (sim_stream::decode(bad, sizeof bad, out) == sim_stream::DecodeError::kOk) {
      // Only t_ns, sequence, and a width that still fits the stride may change unnoticed.
      EXPECT_TRUE((i >= 24 && i < 40) || (i >= 8 && i < 12)) << "byte " << i;
      EXPECT_LE(out.width_px, out.stride_bytes);
      EXPECT_EQ(out.payload_bytes, static_cast<std::uint32_t>(out.stride_bytes) *
                                       static_cast<std::uint32_t>(out.height_px));
    }
  }
}

TEST(SimStream, SenderToCameraWithTheSimulatorsTimestamps) {
  Connected link;
  ASSERT_NO_FATAL_FAILURE(open_connected("basic", link));
  auto& sender = link.sender;
  auto& camera = link.camera;
  EXPECT_EQ(camera->format().width_px, kW);
  EXPECT_EQ(camera->format().height_px, kH);

  for (std::uint64_t seq = 0; seq < 5; ++seq) {
    const std::uint64_t sent_seq = seq == 4 ? 7 : seq;  // a gap of 3 before the last
    const auto f = frame_for(sent_seq, kW + 8);         // a padded stride on the sender's side
    const auto r =
        sender->send(f.data(), kW + 8,
                     1'000'000'000LL + static_cast<std::int64_t>(sent_seq) * 33'000'000, sent_seq);
    EXPECT_EQ(r.delivered, 1);
    FrameView v;
    ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame) << camera->last_error();
    EXPECT_EQ(v.sequence, sent_seq);
    EXPECT_EQ(v.t_ns, 1'000'000'000LL + static_cast<std::int64_t>(sent_seq) * 33'000'000);
    EXPECT_TRUE(matches(v, sent_seq));
    camera->release(v);
  }
  EXPECT_EQ(camera->stats().drops, 3U);
  EXPECT_EQ(camera->stats().bad_frames, 0U);
}

TEST(SimStream, NewestFrameWinsWhenTheConsumerIsSlow) {
  Connected link;
  ASSERT_NO_FATAL_FAILURE(open_connected("newest", link));
  auto& sender = link.sender;
  auto& camera = link.camera;
  for (std::uint64_t seq = 0; seq < 6; ++seq) {
    const auto f = frame_for(seq);
    sender->send(f.data(), kW, static_cast<std::int64_t>(seq), seq);
  }
  FrameView v;
  ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
  EXPECT_EQ(v.sequence, 5U);
  EXPECT_TRUE(matches(v, 5));
  EXPECT_EQ(camera->stats().superseded, 5U);
  EXPECT_EQ(camera->stats().drops, 0U);
  camera->release(v);
}

// A raw server (a peer that need not follow the sender's habits) listening on `path`.
int raw_listen(const std::string& path) {
  const int server = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  ::unlink(path.c_str());
  if (::bind(server, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(server, 2) != 0) {
    ::close(server);
    return -1;
  }
  return server;
}

// Accepts one camera and announces kW x kH to it; returns the connection.
int raw_accept_and_announce(int server) {
  const int c = ::accept(server, nullptr, nullptr);
  std::uint8_t h[sim_stream::kHeaderBytes];
  sim_stream::encode(
      {.kind = sim_stream::Kind::kFormat, .width_px = kW, .height_px = kH, .stride_bytes = kW}, h);
  EXPECT_EQ(::write(c, h, sizeof h), static_cast<ssize_t>(sizeof h));
  return c;
}

void write_all(int fd, const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    ASSERT_GT(n, 0);
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

// issue 18: a peer may send rows wider than the announced width (stride up to 16384, as the
// header allows); the slot holds width x height, so the padding must be read past, not into it.
TEST(SimStream, AWideStrideFromAPeerIsReadRowByRowIntoTheFrame) {
  const std::string path = socket_path("stride");
  const int server = raw_listen(path);
  ASSERT_GE(server, 0);
  constexpr int kStride = sim_stream::kMaxStrideBytes;
  std::thread raw([&] {
    const int c = raw_accept_and_announce(server);
    const auto f = frame_for(7, kStride);
    std::uint8_t h[sim_stream::kHeaderBytes];
    sim_stream::encode({.kind = sim_stream::Kind::kFrame,
                        .width_px = kW,
                        .height_px = kH,
                        .stride_bytes = kStride,
                        .t_ns = 70,
                        .sequence = 7,
                        .payload_bytes = static_cast<std::uint32_t>(kStride * kH)},
                       h);
    write_all(c, h, sizeof h);
    write_all(c, f.data(), f.size());
    ::close(c);
    ::close(server);
  });
  auto camera = open_camera("sim://" + path);
  ASSERT_TRUE(camera);
  ASSERT_TRUE((*camera)->start());
  FrameView v;
  const Status s = (*camera)->next(v, kTimeoutNs);
  raw.join();
  ASSERT_EQ(s, Status::kFrame) << (*camera)->last_error();
  EXPECT_EQ(v.sequence, 7U);
  EXPECT_EQ(v.stride_bytes, kW);
  EXPECT_TRUE(matches(v, 7));
  (*camera)->release(v);
  ::unlink(path.c_str());
}

// issue 18: the sender replaces only a stale socket, never another file at its path, and makes
// its socket 0660 whatever the umask; its destructor removes only the socket it made.
TEST(SimStream, TheSenderReplacesOnlyASocketAndSetsItsMode) {
  const std::string path = socket_path("owned");
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("not a socket\n", f);
    std::fclose(f);
  }
  auto refused = SimFrameSender::listen(path, {.width_px = kW, .height_px = kH});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("not a socket"), std::string::npos)
      << refused.error().message;
  EXPECT_TRUE(std::filesystem::is_regular_file(path));
  ::unlink(path.c_str());

  const mode_t old_mask = ::umask(0);
  auto sender = SimFrameSender::listen(path, {.width_px = kW, .height_px = kH});
  ::umask(old_mask);
  ASSERT_TRUE(sender) << sender.error().message;
  struct stat st {};
  ASSERT_EQ(::lstat(path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, SimFrameSender::kSocketMode);
  // A stale socket from an earlier run is replaced.
  auto again = SimFrameSender::listen(path, {.width_px = kW, .height_px = kH});
  ASSERT_TRUE(again) << again.error().message;
  // The first sender's socket is gone (replaced): its destructor leaves the new one.
  sender->reset();
  EXPECT_EQ(::lstat(path.c_str(), &st), 0);
  again->reset();
  EXPECT_NE(::lstat(path.c_str(), &st), 0);
}

TEST(SimStream, GarbageIsCountedAndTheCameraReconnects) {
  const std::string path = socket_path("garbage");
  // A raw server that announces correctly, then sends a corrupt header.
  const int server = raw_listen(path);
  ASSERT_GE(server, 0);
  std::thread raw([&] {
    const int c = raw_accept_and_announce(server);
    std::uint8_t junk[sim_stream::kHeaderBytes] = {'J', 'U', 'N', 'K'};
    EXPECT_EQ(::write(c, junk, sizeof junk), static_cast<ssize_t>(sizeof junk));
    ::close(c);
    ::close(server);
  });
  Options o;
  o.reopen_min_ms = 5;
  o.reopen_max_ms = 20;
  auto camera = open_camera("sim://" + path, o);
  ASSERT_TRUE(camera);
  ASSERT_TRUE((*camera)->start());
  raw.join();
  FrameView v;
  EXPECT_EQ((*camera)->next(v, 100'000'000), Status::kDeviceLost);
  EXPECT_EQ((*camera)->stats().bad_frames, 1U);
  EXPECT_EQ((*camera)->stats().device_lost, 1U);
  // The real sender comes up on the same path: the camera reconnects and streams.
  auto sender = SimFrameSender::listen(path, {.width_px = kW, .height_px = kH});
  ASSERT_TRUE(sender);
  std::atomic<bool> done{false};
  std::thread feed([&] {
    for (std::uint64_t seq = 0; !done.load(std::memory_order_acquire) && seq < 400; ++seq) {
      const auto f = frame_for(seq);
      (*sender)->send(f.data(), kW, static_cast<std::int64_t>(seq), seq);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  const Status s = (*camera)->next(v, kTimeoutNs);
  done.store(true, std::memory_order_release);
  feed.join();
  ASSERT_EQ(s, Status::kFrame) << (*camera)->last_error();
  EXPECT_TRUE(matches(v, v.sequence));
  EXPECT_EQ((*camera)->stats().reopened, 1U);
  (*camera)->release(v);
}

// The daemon's wiring: the capture thread publishes, the vision thread takes the newest from
// the pool; checksummed content proves no tearing (run under TSan).
TEST(SimStream, PublishedFramesReachAConsumerThreadIntact) {
  Connected link;
  ASSERT_NO_FATAL_FAILURE(open_connected("publish", link));
  auto& sender = link.sender;
  auto& camera = link.camera;
  constexpr std::uint64_t kFrames = 200;
  std::atomic<bool> producing{true};
  std::atomic<int> bad{0};
  std::atomic<std::uint64_t> taken{0};
  core::rt::FramePool* pool = camera->frames();
  std::thread vision([&] {
    std::uint64_t last = 0;
    while (producing.load(std::memory_order_acquire) ||
           taken.load(std::memory_order_relaxed) == 0) {
      auto h = pool->take_newest_wait(20'000'000);
      if (!h) continue;
      const FrameView v =
          from_meta(h.meta(), reinterpret_cast<const std::uint8_t*>(h.data().data()), h.index());
      if (!matches(v, v.sequence) ||
          (taken.load(std::memory_order_relaxed) > 0 && v.sequence <= last)) {
        bad.fetch_add(1, std::memory_order_relaxed);
      }
      last = v.sequence;
      taken.fetch_add(1, std::memory_order_relaxed);
    }
  });
  std::thread feed([&] {
    for (std::uint64_t seq = 0; seq < kFrames; ++seq) {
      const auto f = frame_for(seq);
      sender->send(f.data(), kW, static_cast<std::int64_t>(seq), seq);
    }
  });
  std::uint64_t got = 0;
  while (got < kFrames) {
    FrameView v;
    const Status s = camera->next(v, 500'000'000);
    if (s != Status::kFrame) break;
    got = v.sequence + 1;
    camera->publish(v);
  }
  feed.join();
  producing.store(false, std::memory_order_release);
  vision.join();
  EXPECT_EQ(got, kFrames);
  EXPECT_EQ(bad.load(std::memory_order_relaxed), 0);
  EXPECT_GT(taken.load(std::memory_order_relaxed), 0U);
}

}  // namespace
}  // namespace fbpf::drivers::camera
