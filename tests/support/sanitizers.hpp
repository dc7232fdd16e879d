// Which sanitizer this test binary is built with (GCC defines __SANITIZE_*__, clang has
// __has_feature), so tests can scale their work or skip what a sanitizer cannot run. The macros
// (0 or 1) serve the preprocessor; the constants serve code.
#pragma once

#if defined(__has_feature)
#define FBPF_HAS_FEATURE(feature) __has_feature(feature)
#else
#define FBPF_HAS_FEATURE(feature) 0
#endif

#if defined(__SANITIZE_THREAD__) || FBPF_HAS_FEATURE(thread_sanitizer)
#define FBPF_THREAD_SANITIZER 1
#else
#define FBPF_THREAD_SANITIZER 0
#endif

#if defined(__SANITIZE_ADDRESS__) || FBPF_HAS_FEATURE(address_sanitizer)
#define FBPF_ADDRESS_SANITIZER 1
#else
#define FBPF_ADDRESS_SANITIZER 0
#endif

// Sanitizers that own malloc (a program cannot replace it under them).
#if FBPF_THREAD_SANITIZER || FBPF_ADDRESS_SANITIZER || FBPF_HAS_FEATURE(memory_sanitizer)
#define FBPF_SANITIZER_OWNS_MALLOC 1
#else
#define FBPF_SANITIZER_OWNS_MALLOC 0
#endif

namespace fbpf::test {

inline constexpr bool kThreadSanitizer = FBPF_THREAD_SANITIZER != 0;
inline constexpr bool kAddressSanitizer = FBPF_ADDRESS_SANITIZER != 0;

}  // namespace fbpf::test
