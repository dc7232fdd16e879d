#include "daemon/fbpf/demo_frame.hpp"

#include <opencv2/imgproc.hpp>

namespace fbpf::tool {

namespace {
constexpr int kWidthPx = 720;
constexpr int kHeightPx = 480;
constexpr double kFloorGrey = 140.0;
constexpr double kFloorNoiseSigma = 2.5;  // sensor noise on the plain floor, grey levels
constexpr int kCarpetBlobs = 900;
}  // namespace

cv::Mat make_demo_floor_frame(std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat frame(kHeightPx, kWidthPx, CV_8UC1, cv::Scalar(kFloorGrey));

  // The carpet: an L along the left and bottom edges whose boundary bends across the view.
  cv::Mat carpet_mask(frame.size(), CV_8UC1, cv::Scalar(0));
  const std::vector<cv::Point> carpet = {{0, 60},    {170, 90},  {260, 250}, {430, 330},
                                         {720, 350}, {720, 480}, {0, 480}};
  cv::fillPoly(carpet_mask, std::vector<std::vector<cv::Point>>{carpet}, cv::Scalar(255));

  cv::Mat texture(frame.size(), CV_8UC1, cv::Scalar(95));
  for (int i = 0; i < kCarpetBlobs; ++i) {
    const cv::Point centre(rng.uniform(0, kWidthPx), rng.uniform(0, kHeightPx));
    const int grey = rng.uniform(20, 235);
    if (rng.uniform(0, 2) == 0) {
      const cv::Size half(rng.uniform(3, 14), rng.uniform(3, 14));
      cv::ellipse(texture, centre, half, rng.uniform(0.0, 180.0), 0, 360, cv::Scalar(grey), -1,
                  cv::LINE_AA);
    } else {
      const cv::Point corner = centre + cv::Point(rng.uniform(4, 22), rng.uniform(4, 22));
      cv::rectangle(texture, centre, corner, cv::Scalar(grey), -1, cv::LINE_AA);
    }
  }
  texture.copyTo(frame, carpet_mask);

  // A few objects on the floor in the feature-poor zone's margin.
  cv::rectangle(frame, {560, 40}, {600, 70}, cv::Scalar(60), -1, cv::LINE_AA);
  cv::circle(frame, {470, 120}, 9, cv::Scalar(220), -1, cv::LINE_AA);

  cv::Mat noise(frame.size(), CV_16SC1);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, kFloorNoiseSigma);
  cv::Mat noisy;
  frame.convertTo(noisy, CV_16SC1);
  noisy += noise;
  noisy.convertTo(frame, CV_8UC1);
  return frame;
}

}  // namespace fbpf::tool
