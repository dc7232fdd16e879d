#include "core/sim/floor_map.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/common/enum_names.hpp"

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace fbpf::core::sim {

namespace {

// Lattice noise: random values on a grid of `cell_px`, smoothly interpolated (bicubic).
cv::Mat value_noise(cv::Size size, double cell_px, std::mt19937& rng) {
  const double cell = std::max(cell_px, 1.0);
  const int gw = static_cast<int>(std::ceil(size.width / cell)) + 3;
  const int gh = static_cast<int>(std::ceil(size.height / cell)) + 3;
  cv::Mat grid(gh, gw, CV_32F);
  std::normal_distribution<float> normal(0.0F, 1.0F);
  for (int r = 0; r < gh; ++r) {
    auto* row = grid.ptr<float>(r);
    for (int c = 0; c < gw; ++c) {
      row[c] = normal(rng);
    }
  }
  cv::Mat big;
  cv::resize(
      grid, big,
      cv::Size(static_cast<int>(std::lround(gw * cell)), static_cast<int>(std::lround(gh * cell))),
      0.0, 0.0, cv::INTER_CUBIC);
  const int off = static_cast<int>(cell);
  return big(cv::Rect(off, off, size.width, size.height)).clone();
}

// Several octaves of value noise from `cell_px` down to 2 px, amplitude halving each octave.
cv::Mat fbm(cv::Size size, double cell_px, std::mt19937& rng) {
  cv::Mat sum = cv::Mat::zeros(size, CV_32F);
  double amplitude = 1.0;
  for (double cell = cell_px; cell >= 2.0; cell /= 2.0) {
    cv::scaleAdd(value_noise(size, cell, rng), amplitude, sum, sum);
    amplitude *= 0.6;
  }
  return sum;
}

cv::Mat gravel(cv::Size size, double stone_px, std::mt19937& rng) {
  cv::Mat out(size, CV_32F);
  std::uniform_real_distribution<float> grey(0.0F, 1.0F);
  out.setTo(0.5);
  const double area = static_cast<double>(size.width) * size.height;
  const auto stones = static_cast<long>(2.5 * area / (stone_px * stone_px));
  std::uniform_real_distribution<double> ux(0.0, size.width);
  std::uniform_real_distribution<double> uy(0.0, size.height);
  std::uniform_real_distribution<double> radius(0.3 * stone_px, 0.7 * stone_px);
  std::uniform_real_distribution<double> angle(0.0, 180.0);
  for (long i = 0; i < stones; ++i) {
    const cv::Point2d centre(ux(rng), uy(rng));
    const double a = radius(rng);
    const double b = a * std::uniform_real_distribution<double>(0.5, 1.0)(rng);
    constexpr int kShift = 4;  // sub-pixel drawing
    const cv::Point c(static_cast<int>(centre.x * (1 << kShift)),
                      static_cast<int>(centre.y * (1 << kShift)));
    const cv::Size axes(static_cast<int>(a * (1 << kShift)), static_cast<int>(b * (1 << kShift)));
    cv::ellipse(out, c, axes, angle(rng), 0.0, 360.0, cv::Scalar(static_cast<double>(grey(rng))),
                cv::FILLED, cv::LINE_AA, kShift);
  }
  return out;
}

cv::Mat carpet(cv::Size size, double tuft_px, std::mt19937& rng) {
  cv::Mat out = value_noise(size, tuft_px, rng) * 0.8;
  const double period = std::max(tuft_px / 3.0, 3.0);
  for (int r = 0; r < size.height; ++r) {
    auto* row = out.ptr<float>(r);
    const double sy = std::sin(2.0 * std::numbers::pi * r / period);
    for (int c = 0; c < size.width; ++c) {
      const double sx = std::sin(2.0 * std::numbers::pi * c / period);
      row[c] += static_cast<float>(sx * sy);
    }
  }
  cv::scaleAdd(value_noise(size, 2.0, rng), 0.4, out, out);
  return out;
}

cv::Mat tiles(cv::Size size, double tile_px, std::mt19937& rng) {
  cv::Mat out(size, CV_32F);
  const int tile = std::max(static_cast<int>(tile_px), 4);
  const int grout = std::max(tile / 25, 2);
  const int nx = size.width / tile + 1;
  const int ny = size.height / tile + 1;
  std::vector<float> shade(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  std::normal_distribution<float> normal(0.0F, 0.5F);
  for (float& s : shade) {
    s = normal(rng);
  }
  for (int r = 0; r < size.height; ++r) {
    auto* row = out.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      const bool line = (r % tile) < grout || (c % tile) < grout;
      row[c] = line ? -2.0F : shade[static_cast<std::size_t>((r / tile) * nx + c / tile)];
    }
  }
  cv::scaleAdd(value_noise(size, tile_px / 4.0, rng), 0.2, out, out);
  return out;
}

cv::Mat speckle(cv::Size size, double dot_px, std::mt19937& rng) {
  cv::Mat out = value_noise(size, dot_px * 4.0, rng) * 0.2;
  const double area = static_cast<double>(size.width) * size.height;
  const auto dots = static_cast<long>(0.6 * area / (dot_px * dot_px * 4.0));
  std::uniform_real_distribution<double> ux(0.0, size.width);
  std::uniform_real_distribution<double> uy(0.0, size.height);
  std::uniform_real_distribution<double> radius(0.3 * dot_px, 0.6 * dot_px);
  std::uniform_real_distribution<float> grey(-1.5F, 1.5F);
  for (long i = 0; i < dots; ++i) {
    const cv::Point2d centre(ux(rng), uy(rng));
    cv::circle(out, centre, std::max(1, static_cast<int>(radius(rng))),
               cv::Scalar(static_cast<double>(grey(rng))), cv::FILLED, cv::LINE_AA);
  }
  return out;
}

cv::Mat wood(cv::Size size, double plank_px, std::mt19937& rng) {
  cv::Mat warp = value_noise(size, plank_px, rng);
  cv::Mat out(size, CV_32F);
  const int plank = std::max(static_cast<int>(plank_px), 8);
  std::normal_distribution<float> normal(0.0F, 0.7F);
  std::vector<float> shade(static_cast<std::size_t>(size.height / plank + 1));
  for (float& s : shade) {
    s = normal(rng);
  }
  const double grain = plank_px / 8.0;
  for (int r = 0; r < size.height; ++r) {
    auto* row = out.ptr<float>(r);
    const auto* w = warp.ptr<float>(r);
    for (int c = 0; c < size.width; ++c) {
      const bool seam = r % plank < 2;
      const double g =
          std::sin(2.0 * std::numbers::pi * (r + 3.0 * static_cast<double>(w[c])) / grain);
      row[c] = seam ? -2.5F : shade[static_cast<std::size_t>(r / plank)] + static_cast<float>(g);
    }
  }
  return out;
}

cv::Mat tiled_image(const cv::Mat& image, cv::Size size, double texel_px) {
  cv::Mat grey;
  image.convertTo(grey, CV_32F);
  cv::Mat scaled;
  cv::resize(grey, scaled, cv::Size(), texel_px, texel_px,
             texel_px < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::Mat out(size, CV_32F);
  for (int r = 0; r < size.height; ++r) {
    for (int c = 0; c < size.width; ++c) {
      out.at<float>(r, c) = scaled.at<float>(r % scaled.rows, c % scaled.cols);
    }
  }
  return out;
}

Expected<void> check_texture(const Texture& t) {
  if (!(t.mean >= 0.0 && t.mean <= 255.0)) {
    return make_error("texture mean must be in [0, 255] grey levels", "mean");
  }
  if (!(t.contrast >= 0.0 && t.contrast <= 128.0)) {
    return make_error("texture contrast must be in [0, 128] grey levels", "contrast");
  }
  if (!(t.scale_m > 0.0 && std::isfinite(t.scale_m))) {
    return make_error("texture scale must be > 0 m", "scale_m");
  }
  if (t.kind == TextureKind::kImage && (t.image.empty() || t.image.type() != CV_8UC1)) {
    return make_error("image texture without an 8-bit grey image", "image");
  }
  return {};
}

// The procedural textures, in TextureKind's order; kImage, the last kind, tiles its image.
using Generator = cv::Mat (*)(cv::Size size, double scale_px, std::mt19937& rng);
constexpr std::array<Generator, 7> kGenerators{value_noise, gravel,  carpet, fbm,
                                               tiles,       speckle, wood};
static_assert(kGenerators.size() == static_cast<std::size_t>(TextureKind::kImage));

constexpr std::array<const char*, 8> kTextureKindNames{"plain", "gravel",  "carpet", "noise",
                                                       "tiles", "speckle", "wood",   "image"};

}  // namespace

const char* texture_kind_name(TextureKind kind) {
  return enum_name(kTextureKindNames, kind);
}

bool parse_texture_kind(const std::string& name, TextureKind& out) {
  if (const auto kind = enum_from_name<TextureKind>(kTextureKindNames, name)) {
    out = *kind;
    return true;
  }
  return false;
}

Expected<cv::Mat> draw_texture(const Texture& texture, cv::Size size, double resolution_m) {
  if (auto ok = check_texture(texture); !ok) {
    return Unexpected(ok.error());
  }
  std::mt19937 rng(texture.seed);
  const double scale_px = texture.scale_m / resolution_m;
  cv::Mat pattern;
  if (texture.kind == TextureKind::kImage) {
    pattern = tiled_image(texture.image, size, scale_px);
  } else {
    pattern = kGenerators.at(static_cast<std::size_t>(texture.kind))(size, scale_px, rng);
  }
  // Standardize, then give the texture its mean and contrast exactly (before clipping).
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(pattern, mean, stddev);
  const double gain = stddev[0] > 0.0 ? texture.contrast / stddev[0] : 0.0;
  cv::Mat out;
  pattern.convertTo(out, CV_8U, gain, texture.mean - gain * mean[0]);
  return out;
}

double detail_contrast(const cv::Mat& patch, double resolution_m, double pixel_m) {
  cv::Mat f;
  patch.convertTo(f, CV_32F);
  const double sigma_px = std::max(0.5 * pixel_m / resolution_m, 0.3);
  cv::Mat fine;
  cv::Mat coarse;
  cv::GaussianBlur(f, fine, cv::Size(), sigma_px);
  cv::GaussianBlur(f, coarse, cv::Size(), 4.0 * sigma_px);
  cv::Scalar mean;
  cv::Scalar stddev;
  cv::meanStdDev(fine - coarse, mean, stddev);
  return stddev[0];
}

FloorMap::FloorMap(cv::Mat raster, double resolution_m, double margin_m, const Vec2& size_m)
    : levels_{std::move(raster)},
      resolution_m_(resolution_m),
      margin_m_(margin_m),
      size_m_(size_m) {}

void FloorMap::move_to_huge_pages() {
#ifdef __linux__
  // The renderer reads texels all over the levels (several MB) every frame, between the
  // tracker's passes over its own buffers: with 4 KiB pages most of its time went to TLB
  // misses. One 2 MiB-aligned block, advised for transparent huge pages before it is touched.
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  // Each level starts on a cache line.
  const auto padded_bytes = [](const cv::Mat& level) { return (level.total() + 63) / 64 * 64; };
  std::size_t bytes = 0;
  for (const cv::Mat& level : levels_) {
    bytes += padded_bytes(level);
  }
  bytes = (bytes + kHuge - 1) / kHuge * kHuge;
  // A huge-page aligned block for madvise (no standard allocator aligns to 2 MiB), owned by
  // storage_ with std::free as its deleter.
  void* block = std::aligned_alloc(kHuge, bytes);  // NOLINT(*-no-malloc,*-owning-memory)
  if (block == nullptr) {
    return;  // the levels stay where they are
  }
  madvise(block, bytes, MADV_HUGEPAGE);  // advice only: without it the block still works
  storage_.reset(block, [](void* p) { std::free(p); });  // NOLINT(*-no-malloc,*-owning-memory)
  auto* at = static_cast<std::uint8_t*>(block);
  for (cv::Mat& level : levels_) {
    cv::Mat moved(level.rows, level.cols, CV_8UC1, at);
    level.copyTo(moved);
    level = moved;
    at += padded_bytes(level);
  }
#endif
}

Vec2 FloorMap::world_to_raster(const Vec2& p_m) const {
  return {(p_m.x() + margin_m_) / resolution_m_ - 0.5,
          (size_m_.y() + margin_m_ - p_m.y()) / resolution_m_ - 0.5};
}

Vec2 FloorMap::raster_to_world(const Vec2& p_px) const {
  return {(p_px.x() + 0.5) * resolution_m_ - margin_m_,
          size_m_.y() + margin_m_ - (p_px.y() + 0.5) * resolution_m_};
}

Expected<FloorMap> FloorMap::build(const Arena& arena, const FloorMapOptions& options) {
  if (!(options.resolution_m > 0.0) || !(options.margin_m >= 0.0) || options.levels < 1 ||
      options.levels > 10) {
    return make_error("floor map resolution must be > 0, margin >= 0, levels in [1, 10]");
  }
  if (!(arena.size_m.x() > 0.0 && arena.size_m.y() > 0.0)) {
    return make_error("arena size must be positive", "size_m");
  }
  const cv::Size size(static_cast<int>(std::ceil((arena.size_m.x() + 2.0 * options.margin_m) /
                                                 options.resolution_m)),
                      static_cast<int>(std::ceil((arena.size_m.y() + 2.0 * options.margin_m) /
                                                 options.resolution_m)));
  auto base = draw_texture(arena.floor, size, options.resolution_m);
  if (!base) {
    return Unexpected(base.error());
  }
  FloorMap map(std::move(*base), options.resolution_m, options.margin_m, arena.size_m);
  for (const Region& region : arena.regions) {
    if (region.polygon_m.size() < 3) {
      return make_error("region \"" + region.name + "\" needs at least 3 points", "polygon");
    }
    constexpr int kShift = 4;
    std::vector<cv::Point> points;
    std::vector<cv::Point2f> raster_points;
    for (const Vec2& p : region.polygon_m) {
      const Vec2 r = map.world_to_raster(p);
      raster_points.emplace_back(static_cast<float>(r.x()), static_cast<float>(r.y()));
      points.emplace_back(static_cast<int>(std::lround(r.x() * (1 << kShift))),
                          static_cast<int>(std::lround(r.y() * (1 << kShift))));
    }
    cv::Rect box = cv::boundingRect(raster_points) & cv::Rect(0, 0, size.width, size.height);
    if (box.empty()) {
      continue;  // entirely outside the raster
    }
    auto patch = draw_texture(region.texture, box.size(), options.resolution_m);
    if (!patch) {
      Error e = patch.error();
      e.message = "region \"" + region.name + "\": " + e.message;
      return Unexpected(std::move(e));
    }
    cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(255), cv::LINE_8,
                 kShift, -box.tl() * (1 << kShift));
    patch->copyTo(map.levels_.front()(box), mask);
  }
  for (int level = 1; level < options.levels; ++level) {
    cv::Mat down;
    cv::pyrDown(map.levels_.back(), down);
    map.levels_.push_back(std::move(down));
  }
  map.move_to_huge_pages();
  return map;
}

}  // namespace fbpf::core::sim
