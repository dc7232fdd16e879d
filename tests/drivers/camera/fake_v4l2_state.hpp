// The fake V4L2 card's state (fake_v4l2_device.hpp): format, buffers and the frame clock, and
// the ioctl handler's entry. Shared by fake_v4l2_device.cpp (the testbed and the public
// functions) and fake_v4l2_ioctl.cpp (what the card answers to each ioctl); not for tests.
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <mutex>
#include <stdexcept>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sys/mman.h>
#include <umockdev.h>
#include <unistd.h>

#include "core/common/units.hpp"
#include "tests/drivers/camera/fake_v4l2_device.hpp"

namespace fbpf::test {

using core::kNsPerS;
inline constexpr std::size_t kPageBytes = 4096;
inline constexpr std::uint8_t kPadByte = 0xEE;

inline std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

struct FakeV4l2Device::State {
  FakeV4l2Config config;
  std::string name;
  std::string syspath;
  UMockdevTestbed* testbed = nullptr;
  UMockdevIoctlBase* handler = nullptr;
  std::string node_path;  // the testbed's file behind /dev/<name>

  mutable std::mutex mutex;
  bool gone = false;
  // Format state.
  std::uint32_t fourcc = V4L2_PIX_FMT_YUYV;
  std::uint32_t field = V4L2_FIELD_INTERLACED;
  int width = 0, height = 0, bytesperline = 0;
  std::uint32_t sizeimage = 0;
  int input = 0;
  std::uint64_t standard = V4L2_STD_NTSC_M;
  // Buffers.
  std::uint32_t count = 0;
  std::size_t buffer_bytes = 0;
  std::uint8_t* map = nullptr;
  std::size_t map_bytes = 0;
  struct Meta {
    bool queued = false, done = false;
    v4l2_buffer info{};
  };
  std::vector<Meta> buffers;
  std::deque<std::uint32_t> queued, done;
  // Streaming.
  bool streaming = false;
  std::int64_t t0_ns = 0;
  std::uint64_t k = 0;  // next frame (field) to complete
  std::uint32_t gap_offset = 0;
  bool on_demand_armed = true;
  // Faults and records.
  int errors = 0;
  int oversized = 0;
  static constexpr std::uint32_t kOversizedBytesUsed = 0x80000000U;
  FakeV4l2Counts counts;  // with the pending EAGAINs and EINTRs
  std::vector<FakeFrameRecord> completed, dequeued;

  [[nodiscard]] std::int64_t period_ns() const {
    return static_cast<std::int64_t>(static_cast<double>(kNsPerS) / config.rate_hz);
  }
  [[nodiscard]] bool has_format(std::uint32_t f) const {
    return std::find(config.formats.begin(), config.formats.end(), f) != config.formats.end();
  }

  void set_format(std::uint32_t want_fourcc, std::uint32_t want_field) {
    fourcc = has_format(want_fourcc) ? want_fourcc : config.formats.front();
    width = config.width_px;
    const bool alternate = want_field == V4L2_FIELD_ALTERNATE && config.alternate_supported;
    field = alternate ? static_cast<std::uint32_t>(V4L2_FIELD_ALTERNATE) : config.field;
    height = alternate ? config.height_px / 2 : config.height_px;
    const bool compressed = fourcc == V4L2_PIX_FMT_MJPEG;
    const int bpp = fourcc == V4L2_PIX_FMT_YUYV ? 2 : 1;
    bytesperline = compressed ? 0 : width * bpp + config.bytesperline_pad;
    sizeimage = compressed ? static_cast<std::uint32_t>(width * height * 2)
                           : static_cast<std::uint32_t>(bytesperline * height);
  }

  void free_buffers() {
    if (map != nullptr) {
      ::munmap(map, map_bytes);
      map = nullptr;
    }
    count = 0;
    buffers.clear();
    queued.clear();
    done.clear();
    streaming = false;
  }

  bool allocate(std::uint32_t n) {
    free_buffers();
    buffer_bytes = (sizeimage + kPageBytes - 1) / kPageBytes * kPageBytes;
    map_bytes = buffer_bytes * n;
    const int fd = ::open(node_path.c_str(), O_RDWR);
    if (fd < 0) return false;
    if (::ftruncate(fd, static_cast<off_t>(map_bytes)) != 0) {
      ::close(fd);
      return false;
    }
    void* p = ::mmap(nullptr, map_bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) return false;
    map = static_cast<std::uint8_t*>(p);
    count = n;
    buffers.assign(n, Meta{});
    for (std::uint32_t i = 0; i < n; ++i) {
      v4l2_buffer& b = buffers[i].info;
      b.index = i;
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.length = static_cast<std::uint32_t>(buffer_bytes);
      b.m.offset = static_cast<std::uint32_t>(i * buffer_bytes);
    }
    return true;
  }

  // Draws frame `sequence` (or one field of it) into buffer `index`; returns bytesused.
  std::uint32_t draw(std::uint32_t index, std::uint32_t sequence, std::uint32_t buffer_field) {
    std::uint8_t* dst = map + static_cast<std::size_t>(index) * buffer_bytes;
    if (!config.fill_content) return sizeimage;
    // A field buffer holds every other line of the frame, starting at line 0 (top) or 1.
    const int row_step = field == V4L2_FIELD_ALTERNATE ? 2 : 1;
    const int row0 = field == V4L2_FIELD_ALTERNATE && buffer_field == V4L2_FIELD_BOTTOM ? 1 : 0;
    if (fourcc == V4L2_PIX_FMT_MJPEG) {
      cv::Mat grey(height, width, CV_8U);
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          grey.at<std::uint8_t>(y, x) = pattern(sequence, x, row0 + row_step * y);
        }
      }
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", grey, jpeg, {cv::IMWRITE_JPEG_QUALITY, 98});
      const std::size_t n = std::min<std::size_t>(jpeg.size(), buffer_bytes);
      std::memcpy(dst, jpeg.data(), n);
      return static_cast<std::uint32_t>(n);
    }
    for (int y = 0; y < height; ++y) {
      std::uint8_t* row =
          dst + static_cast<std::size_t>(y) * static_cast<std::size_t>(bytesperline);
      const int frame_y = row0 + row_step * y;
      if (fourcc == V4L2_PIX_FMT_YUYV) {
        for (int x = 0; x < width; ++x) {
          row[2 * x] = pattern(sequence, x, frame_y);
          // Chroma that differs from the luma everywhere: a wrong byte order shows.
          row[2 * x + 1] = static_cast<std::uint8_t>(pattern(sequence, x, frame_y) ^ 0x80);
        }
        std::memset(row + 2 * width, kPadByte, static_cast<std::size_t>(bytesperline - 2 * width));
      } else {
        for (int x = 0; x < width; ++x)
          row[x] = pattern(sequence, x, frame_y);
        std::memset(row + width, kPadByte, static_cast<std::size_t>(bytesperline - width));
      }
    }
    return sizeimage;
  }

  void complete_frame(std::int64_t t_ns) {
    const bool alternate = field == V4L2_FIELD_ALTERNATE;
    // NTSC sends the bottom field first.
    const std::uint32_t buffer_field =
        alternate ? static_cast<std::uint32_t>(k % 2 == 0 ? V4L2_FIELD_BOTTOM : V4L2_FIELD_TOP)
                  : field;
    const auto sequence = static_cast<std::uint32_t>((alternate ? k / 2 : k) + gap_offset);
    ++k;
    if (queued.empty()) {
      ++counts.lost_no_buffer;
      return;
    }
    const std::uint32_t index = queued.front();
    queued.pop_front();
    Meta& m = buffers[index];
    m.queued = false;
    m.done = true;
    const bool error = errors > 0;
    if (error) --errors;
    m.info.bytesused = error ? 0 : draw(index, sequence, buffer_field);
    if (!error && oversized > 0) {
      --oversized;
      m.info.bytesused = kOversizedBytesUsed;
    }
    m.info.flags = config.timestamp_flags | V4L2_BUF_FLAG_DONE | (error ? V4L2_BUF_FLAG_ERROR : 0);
    m.info.field = buffer_field;
    m.info.sequence = sequence;
    m.info.timestamp.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
    m.info.timestamp.tv_usec = static_cast<suseconds_t>((t_ns % kNsPerS) / 1000);
    done.push_back(index);
    completed.push_back({sequence, (t_ns / 1000) * 1000, buffer_field, error});
  }

  // Completes every frame due by now (in time order).
  void advance() {
    if (!streaming || config.rate_hz <= 0.0) return;
    const std::int64_t now = now_ns();
    const std::int64_t period = period_ns();
    while (t0_ns + static_cast<std::int64_t>(k) * period <= now) {
      complete_frame(t0_ns + static_cast<std::int64_t>(k) * period);
    }
  }

  gboolean handle(UMockdevIoctlClient* client);
};

}  // namespace fbpf::test
