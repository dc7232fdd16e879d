#include "drivers/camera/open_camera.hpp"

#include <string>

#include "drivers/camera/sim_camera.hpp"
#include "drivers/camera/v4l2_camera.hpp"
#include "drivers/camera/video_file_camera.hpp"

namespace fbpf::drivers::camera {

Expected<std::unique_ptr<Camera>> open_camera(std::string_view uri, const Options& options) {
  auto parsed = parse_uri(uri);
  if (!parsed) return Unexpected(parsed.error());
  Options o = options;
  o.uri = std::string(uri);
  if (auto ok = apply_query(parsed->query, o); !ok) return Unexpected(ok.error());
  const std::string& scheme = parsed->scheme;
  std::unique_ptr<Camera> camera;
  if (scheme == "v4l2") {
    camera = std::make_unique<V4l2Camera>(parsed->path, o);
  } else if (scheme == "file") {
    camera = std::make_unique<VideoFileCamera>(VideoFileCamera::Kind::kClip, parsed->path, o);
  } else if (scheme == "images") {
    camera = std::make_unique<VideoFileCamera>(VideoFileCamera::Kind::kImages, parsed->path, o);
  } else if (scheme == "sim") {
    camera = std::make_unique<SimCamera>(parsed->path, o);
  } else {
    return make_error("camera URI \"" + std::string(uri) + "\": unknown scheme \"" + scheme +
                      "\" (v4l2, file, images, sim)");
  }
  return camera;
}

}  // namespace fbpf::drivers::camera
