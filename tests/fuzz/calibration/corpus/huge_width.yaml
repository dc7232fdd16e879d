%YAML:1.0
---
image_width: 1e20
image_height: 480
