#include "tests/unit/vision/render.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace fbpf::test {

cv::Mat make_texture(int size_px, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat acc(size_px, size_px, CV_32F, cv::Scalar(0));
  for (double sigma : {1.0, 2.5, 6.0}) {
    cv::Mat noise(size_px, size_px, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma);
    cv::normalize(noise, noise, 0.0, 1.0, cv::NORM_MINMAX);
    acc += noise;
  }
  cv::Mat texture;
  cv::normalize(acc, acc, 0.0, 255.0, cv::NORM_MINMAX);
  acc.convertTo(texture, CV_8U);
  const int specks = size_px * size_px / 400;
  for (int i = 0; i < specks; ++i) {
    const cv::Point c(rng.uniform(0, size_px), rng.uniform(0, size_px));
    cv::circle(texture, c, rng.uniform(1, 4), cv::Scalar(rng.uniform(0, 2) ? 255 : 0), -1,
               cv::LINE_AA);
  }
  return texture;
}

cv::Mat make_blank(int size_px, int grey) {
  return cv::Mat(size_px, size_px, CV_8U, cv::Scalar(grey));
}

cv::Matx33d frame_homography(int k, const Motion& m, cv::Size image, int texture_px) {
  const double t = static_cast<double>(k);
  const double cx = image.width / 2.0;
  const double cy = image.height / 2.0;
  const double c = texture_px / 2.0;
  const double angle = m.rotation_rad * t;
  const double s = std::pow(m.scale_per_frame, t);
  // texture -> centred on the camera start, then rotate/scale about the image centre, shift.
  const cv::Matx33d to_image(1, 0, cx - c, 0, 1, cy - c, 0, 0, 1);
  const cv::Matx33d centre(1, 0, -cx, 0, 1, -cy, 0, 0, 1);
  const cv::Matx33d rs(s * std::cos(angle), -s * std::sin(angle), 0, s * std::sin(angle),
                       s * std::cos(angle), 0, 0, 0, 1);
  const cv::Matx33d back(1, 0, cx + m.shift_u_px * t, 0, 1, cy + m.shift_v_px * t, 0, 0, 1);
  const cv::Matx33d tilt(1, 0, 0, 0, 1, 0, m.tilt * t, 0.5 * m.tilt * t, 1);
  const cv::Matx33d tilt_c = cv::Matx33d(1, 0, cx, 0, 1, cy, 0, 0, 1) * tilt * centre;
  return back * rs * centre * tilt_c * to_image;
}

cv::Mat render(const cv::Mat& texture, const cv::Matx33d& h, cv::Size size, double noise_sigma,
               std::uint64_t noise_seed) {
  cv::Mat image;
  cv::warpPerspective(texture, image, cv::Mat(h), size, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  if (noise_sigma > 0.0) {
    cv::Mat noise(size, CV_32F);
    cv::RNG rng(noise_seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, noise_sigma);
    cv::Mat f;
    image.convertTo(f, CV_32F);
    f += noise;
    f.convertTo(image, CV_8U);
  }
  return image;
}

cv::Point2d transfer(const cv::Matx33d& h_a, const cv::Matx33d& h_b, cv::Point2d p) {
  const cv::Vec3d q = h_b * h_a.inv() * cv::Vec3d(p.x, p.y, 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

std::vector<cv::Mat> render_sequence(const cv::Mat& texture, const Motion& motion, int frames,
                                     cv::Size size, double noise_sigma,
                                     std::vector<cv::Matx33d>* homographies) {
  std::vector<cv::Mat> out;
  for (int k = 0; k < frames; ++k) {
    const cv::Matx33d h = frame_homography(k, motion, size, texture.cols);
    if (homographies) homographies->push_back(h);
    out.push_back(render(texture, h, size, noise_sigma, 1000 + static_cast<std::uint64_t>(k)));
  }
  return out;
}

}  // namespace fbpf::test
