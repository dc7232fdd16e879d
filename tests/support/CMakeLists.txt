# What several test folders and the benchmarks share. An object library, so that the replaced
# operator new and malloc are linked whether or not the program names them.
add_library(fbpf_test_alloc_counter OBJECT alloc_counter.cpp)
target_include_directories(fbpf_test_alloc_counter PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fbpf_test_alloc_counter PRIVATE fbpf::build_flags)

# The counter itself (also under ASan+UBSan and TSan, where only operator new is replaced).
if(FBPF_BUILD_TESTS)
  fbpf_test(NAME test_alloc_counter SOURCES alloc_counter_test.cpp LIBS fbpf_test_alloc_counter
    LABELS unit threads)
endif()
