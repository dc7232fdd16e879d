# Pure adapters between the controller's edges and the wire types: Setpoint → CRTP packets,
# MocapPose → PoseInput, TrackResult → VisionInput. The daemon and the simulator use the same.
fbpf_library(NAME core_adapters
  SOURCES setpoint_packets.cpp pose_input.cpp vision_input.cpp
  PUBLIC fbpf::core_control fbpf::core_proto_crtp fbpf::core_vision fbpf::core_fbpf)
