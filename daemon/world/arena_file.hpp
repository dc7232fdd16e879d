// Arena files (config/arenas/*.toml): the floor, textured regions, start, goal, flight height
// and the camera's photometric model, read into core/sim's Arena. Errors name the file, the line
// and the key; unknown keys are errors. The file format is documented in
// config/arenas/README.md.
// Thread context: thread-bound (tool start-up).
#pragma once

#include <filesystem>
#include <string>

#include "core/common/expected.hpp"
#include "core/sim/arena.hpp"
#include "core/sim/camera_renderer.hpp"

namespace fbpf::world {

struct ArenaFile {
  core::sim::Arena arena;
  core::sim::PhotometricOptions photometric;
  std::filesystem::path path;
};

// Parses an arena file's text; image textures are read relative to `path`'s directory.
[[nodiscard]] Expected<ArenaFile> parse_arena(const std::string& text,
                                              const std::filesystem::path& path);
[[nodiscard]] Expected<ArenaFile> load_arena(const std::filesystem::path& path);

}  // namespace fbpf::world
