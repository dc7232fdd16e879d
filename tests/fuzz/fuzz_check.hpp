// The fuzz targets' property check: a broken property aborts, which libFuzzer reports as a
// crash with the input that caused it.
#pragma once

#include <cstdlib>

namespace fbpf::fuzz {

inline void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace fbpf::fuzz
