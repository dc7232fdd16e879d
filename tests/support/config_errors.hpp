// The config tests' error checks: a TOML text that parse_config must refuse, and what its
// message must say (the whole message, or the file:line: key part of it).
#pragma once

#include <string>

#include <gtest/gtest.h>

#include "daemon/common/config.hpp"

namespace fbpf::config::testing {

// `text`, read as the file `file`, fails with exactly `expected`.
inline void expect_error(const std::string& text, const std::string& expected,
                         const std::string& file = "cfg.toml") {
  const auto c = parse_config(text, file);
  ASSERT_FALSE(c.has_value()) << text;
  EXPECT_EQ(c.error().message, expected);
}

// `text`, read as the file `file`, fails with a message that contains `where`.
inline void expect_error_naming(const std::string& text, const std::string& where,
                                const std::string& file = "cfg.toml") {
  const auto c = parse_config(text, file);
  ASSERT_FALSE(c.has_value()) << text;
  EXPECT_NE(c.error().message.find(where), std::string::npos) << c.error().message;
}

}  // namespace fbpf::config::testing
