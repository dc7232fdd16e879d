fbpf_test(NAME test_config SOURCES config_test.cpp control_config_test.cpp LIBS fbpf::app_config)
fbpf_test(NAME test_config_radio SOURCES radio_config_test.cpp daemon_config_test.cpp
  LIBS fbpf::app_config)
fbpf_test(NAME test_stop_signals SOURCES stop_signals_test.cpp LIBS fbpf::app_config
  LABELS unit threads)
