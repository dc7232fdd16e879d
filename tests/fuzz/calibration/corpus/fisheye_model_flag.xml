<?xml version="1.0"?>
<opencv_storage>
<image_width>720</image_width>
<image_height>480</image_height>
<fisheye_model>1</fisheye_model>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>348.67 0. 359.5 0. 316.97 239.5 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>4</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>-0.015 0.002 0. 0.</data></distortion_coefficients>
</opencv_storage>
