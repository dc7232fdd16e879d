fbpf_test(NAME test_closed_loop
  SOURCES closed_loop_test.cpp
  LIBS fbpf::world fbpf::platform
  LABELS integration
  TIMEOUT 300
  DEPENDS fbpf)
