# Every subfolder with a CMakeLists.txt.
fbpf_add_subdirectories()
