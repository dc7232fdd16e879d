# The simulated world of the paper's experiment: arena files, the paper's setup, the modes, the
# trial inputs and the camera calibration. `fbpf experiment` and a live simulator fly it.
fbpf_library(NAME world
  SOURCES arena_file.cpp modes.cpp paper_setup.cpp premise_probe.cpp
  PUBLIC fbpf::core_sim_loop fbpf::app_config fbpf::opencv
  PRIVATE fbpf::platform)

# The live world (`fbpf sim`): the same world on the real clock behind CRTP over UDP, NatNet and
# a sim:// camera, for fbpfd to fly in.
fbpf_library(NAME world_live
  SOURCES live_world.cpp live_crtp.cpp live_logparam.cpp
  PUBLIC fbpf::world fbpf::drivers_mocap_natnet fbpf::core_sim_log_param
  PRIVATE fbpf::drivers_camera fbpf::platform fbpf::core_fbpf fbpf::core_rt)
