// Writes the seed corpus of fuzz_sim_stream into the directory given (tests/fuzz/sim_stream/
// corpus): whole streams as a sim:// sender would send them, from the project's encoder.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/camera/sim_stream.hpp"

namespace {

namespace ss = fbpf::drivers::camera::sim_stream;
using Bytes = std::vector<std::uint8_t>;

void header(Bytes& out, const ss::Header& h) {
  std::uint8_t raw[ss::kHeaderBytes];
  ss::encode(h, raw);
  out.insert(out.end(), raw, raw + sizeof raw);
}

// An announcement of w x h, then `frames` frames of rows `stride` wide.
Bytes stream(int w, int h, int stride, int frames) {
  Bytes out;
  header(out, {.kind = ss::Kind::kFormat, .width_px = w, .height_px = h, .stride_bytes = w});
  for (int i = 0; i < frames; ++i) {
    header(out, {.kind = ss::Kind::kFrame,
                 .width_px = w,
                 .height_px = h,
                 .stride_bytes = stride,
                 .t_ns = 1'000'000 * i,
                 .sequence = static_cast<std::uint64_t>(i),
                 .payload_bytes = static_cast<std::uint32_t>(stride * h)});
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < stride; ++x)
        out.push_back(static_cast<std::uint8_t>(x + y + i));
    }
  }
  return out;
}

bool write(const std::string& dir, const char* name, const Bytes& bytes) {
  std::ofstream f(dir + "/" + name, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(f);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  Bytes bad = stream(8, 4, 8, 1);
  bad[ss::kHeaderBytes] = 'X';  // the frame's magic
  const bool ok = write(dir, "two_frames_8x4", stream(8, 4, 8, 2)) &&
                  write(dir, "stride_padding_6x3", stream(6, 3, 16, 1)) &&
                  write(dir, "announce_only_16x16", stream(16, 16, 16, 0)) &&
                  write(dir, "bad_frame_header", bad);
  return ok ? 0 : 1;
}
