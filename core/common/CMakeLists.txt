fbpf_library(NAME core_common)
