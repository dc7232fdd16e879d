// Test sequences with exact ground truth: a floor texture seen by a downward camera, each frame
// the texture warped by a known homography (texture pixels -> image pixels), plus sensor noise.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace fbpf::test {

// A gravel-like texture: noise blurred at several scales plus sharp dark and bright specks,
// stretched to full 8-bit contrast. Deterministic for a seed.
cv::Mat make_texture(int size_px, std::uint64_t seed);

// A blank floor: constant grey (noise is added by render()).
cv::Mat make_blank(int size_px, int grey = 128);

struct Motion {
  double shift_u_px = 3.0;  // image motion per frame
  double shift_v_px = -1.5;
  double rotation_rad = 0.004;     // per frame, about the image centre
  double scale_per_frame = 1.002;  // per frame
  double tilt = 2e-6;              // projective part, per frame (perspective of a tilting camera)
};

// The homography of frame k (texture pixels -> image pixels) for a camera that starts over the
// texture's centre and moves by `motion` every frame.
cv::Matx33d frame_homography(int k, const Motion& motion, cv::Size image, int texture_px);

// Warps `texture` by `h` into an image of `size` and adds Gaussian noise of `noise_sigma` DN.
cv::Mat render(const cv::Mat& texture, const cv::Matx33d& h, cv::Size size, double noise_sigma,
               std::uint64_t noise_seed);

// Where the image point `p` of frame a lands in frame b (ground truth).
cv::Point2d transfer(const cv::Matx33d& h_a, const cv::Matx33d& h_b, cv::Point2d p);

// A whole sequence.
std::vector<cv::Mat> render_sequence(const cv::Mat& texture, const Motion& motion, int frames,
                                     cv::Size size, double noise_sigma,
                                     std::vector<cv::Matx33d>* homographies = nullptr);

}  // namespace fbpf::test
