# Seeds: the queries the URIs of config/fbpf.toml and the docs write, and a few refusals.
fbpf_fuzz(NAME fuzz_uri_query SOURCES fuzz_uri_query.cpp LIBS fbpf::core_common
  CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
