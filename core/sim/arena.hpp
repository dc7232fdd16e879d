// The simulated world's layout: an arena's floor (a plain base and textured regions), start, goal
// and the camera height the experiment flies at. Loaded from config/arenas/*.toml by the tools
// (daemon/world/arena_file.hpp); here only the plain description. World frame: x, y on the floor
// in metres from the arena's corner, z up.
// Thread context: plain data.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

namespace fbpf::core::sim {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

// Kinds of procedural surface. Every kind draws a pattern of grey levels around `mean` whose
// standard deviation is `contrast` grey levels (8-bit, before camera noise), at `scale_m`.
enum class TextureKind {
  kPlain,    // smooth low-contrast mottling (a painted or linoleum floor): no corners of its own
  kGravel,   // dense random stones of random grey: corners everywhere (the paper's carpets)
  kCarpet,   // woven pile: a fine weave plus random tufts
  kNoise,    // multi-octave value noise (fBm)
  kTiles,    // square tiles with grout lines and per-tile shade
  kSpeckle,  // random dots on a base (terrazzo)
  kWood,     // planks with grain along x
  kImage,    // an image file, tiled at scale_m per image pixel
};

struct Texture {
  TextureKind kind = TextureKind::kPlain;
  double mean = 128.0;     // grey level, [0, 255]
  double contrast = 2.0;   // standard deviation of the pattern, grey levels
  double scale_m = 0.01;   // characteristic feature size (stone, tile, tuft)
  std::uint32_t seed = 1;  // pattern seed: the floor is the same in every trial
  cv::Mat image;           // kImage only: 8-bit grey, loaded by the tool
  std::string image_path;  // kImage only: where it came from (reports)
};

// A textured region drawn over the base, in file order (later regions paint over earlier).
struct Region {
  std::string name;
  std::vector<Vec2> polygon_m;  // closed polygon, counter-clockwise or not; ≥ 3 points
  Texture texture;
};

struct Arena {
  std::string name;
  std::string why;  // the arena file's explanation of its shape (reports)
  Vec2 size_m{4.0, 3.0};
  Texture floor;  // the base everywhere, also around the arena (the camera sees beyond it)
  std::vector<Region> regions;
  Vec2 start_m{0.5, 1.5};
  Vec2 goal_m{3.5, 1.5};
  double goal_radius_m = 0.15;
  double flight_height_m = 0.45;  // camera height above the floor
  double start_yaw_rad = 0.0;
};

// Names of the texture kinds as arena files write them ("gravel").
[[nodiscard]] const char* texture_kind_name(TextureKind kind);
[[nodiscard]] bool parse_texture_kind(const std::string& name, TextureKind& out);

}  // namespace fbpf::core::sim
