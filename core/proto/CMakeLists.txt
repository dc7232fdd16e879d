# Wire codecs, bytes <-> structs: one subdirectory per protocol.
fbpf_add_subdirectories()
