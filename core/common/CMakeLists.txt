# Shared by every module: Expected, the units, the clock source, the URI query parser.
fbpf_library(NAME core_common SOURCES uri_query.cpp)
