# Motion-capture drivers, one subdirectory per backend.
fbpf_add_subdirectories()
