# Unit tests mirror core/ (unit/<module>), driver tests use fakes (drivers/), integration tests
# run whole programs (integration/), fuzz targets build with clang (fuzz/); support/ holds what
# several of them share (the allocation counter, the sanitizer flags).
fbpf_add_subdirectories(support unit drivers integration fuzz)
