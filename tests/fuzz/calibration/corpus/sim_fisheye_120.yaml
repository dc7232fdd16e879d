%YAML:1.0
---
# The simulated downward camera (fbpf experiment): a 120° fisheye on an analog 720x480 capture.
# Kannala-Brandt (cv::fisheye): r = θ(1 + k1θ² + k2θ⁴ + k3θ⁶ + k4θ⁸). fx puts the image's left
# and right edges (360 px from the centre) at θ = 60°: a 120° horizontal field of view. NTSC
# pixels are narrower than tall (pixel aspect 10/11), so fy = fx / 1.1: 88° vertically.
# Written in the layout OpenCV's calibration tools write; core/vision reads it as any other.
image_width: 720
image_height: 480
model: fisheye
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 348.67, 0., 359.5, 0., 316.97, 239.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ -0.015, 0.002, 0., 0. ]
