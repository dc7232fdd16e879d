// The one URI query parser (core/common/uri_query.hpp): splitting, percent-decoding, the
// refusals, each with the key named.
#include "core/common/uri_query.hpp"

#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace fbpf::core {
namespace {

using Pairs = std::vector<std::pair<std::string, std::string>>;

Pairs pairs(std::string_view query) {
  auto params = parse_uri_query(query);
  EXPECT_TRUE(params) << query << ": " << params.error().message;
  Pairs out;
  if (params) {
    for (const QueryParam& p : *params)
      out.emplace_back(p.key, p.value);
  }
  return out;
}

Error error_of(std::string_view query) {
  auto params = parse_uri_query(query);
  EXPECT_FALSE(params) << query << " was accepted";
  return params ? Error{} : params.error();
}

TEST(UriQuery, SplitsPairsInOrder) {
  EXPECT_EQ(pairs("local=127.0.0.1&unicast=1&body=3"),
            (Pairs{{"local", "127.0.0.1"}, {"unicast", "1"}, {"body", "3"}}));
  EXPECT_EQ(pairs("b=2&a=1"), (Pairs{{"b", "2"}, {"a", "1"}})) << "order kept, not sorted";
  EXPECT_TRUE(pairs("").empty());
}

TEST(UriQuery, PercentDecodesKeysAndValues) {
  EXPECT_EQ(pairs("body=Rigid%20Body"), (Pairs{{"body", "Rigid Body"}}));
  EXPECT_EQ(pairs("b%6Fdy=%41%62"), (Pairs{{"body", "Ab"}})) << "keys too; both hex cases";
  EXPECT_EQ(pairs("body=a%26b%3Dc"), (Pairs{{"body", "a&b=c"}}))
      << "escaped separators are data, not separators";
  EXPECT_EQ(pairs("body=%25"), (Pairs{{"body", "%"}}));
  EXPECT_EQ(pairs("body=%C3%A9"), (Pairs{{"body", "\xC3\xA9"}})) << "bytes, UTF-8 passes through";
}

TEST(UriQuery, PlusIsAPlusSign) {
  // RFC 3986: '+' has no special meaning in a query; plus-for-space is HTML form encoding.
  EXPECT_EQ(pairs("body=Rigid+Body"), (Pairs{{"body", "Rigid+Body"}}));
  EXPECT_EQ(pairs("body=%2B"), (Pairs{{"body", "+"}}));
}

TEST(UriQuery, OtherBytesStandForThemselves) {
  EXPECT_EQ(pairs("body=Rigid Body"), (Pairs{{"body", "Rigid Body"}}));
  EXPECT_EQ(pairs("rate=29.97&x=a=b"), (Pairs{{"rate", "29.97"}, {"x", "a=b"}}))
      << "split at the first '='";
}

TEST(UriQuery, EmptyValuesAreValues) {
  EXPECT_EQ(pairs("body="), (Pairs{{"body", ""}}));
  EXPECT_EQ(pairs("body=&unicast=0"), (Pairs{{"body", ""}, {"unicast", "0"}}));
}

TEST(UriQuery, EmptyPiecesAreSkipped) {
  EXPECT_EQ(pairs("a=1&&b=2&"), (Pairs{{"a", "1"}, {"b", "2"}}));
  EXPECT_EQ(pairs("&"), Pairs{});
}

TEST(UriQuery, BadEscapesAreRefusedNamingTheKey) {
  for (const char* query : {"body=%G1", "body=%1G", "body=abc%", "body=%4"}) {
    const Error e = error_of(query);
    EXPECT_NE(e.message.find("\"body\""), std::string::npos) << query << ": " << e.message;
    EXPECT_NE(e.message.find("percent escape"), std::string::npos) << e.message;
    EXPECT_NE(e.message.find("value"), std::string::npos) << e.message;
    EXPECT_EQ(e.field, "body") << query;
  }
  EXPECT_NE(error_of("body=%G1").message.find("\"%G1\""), std::string::npos) << "the escape shown";
  EXPECT_NE(error_of("body=abc%").message.find("\"%\""), std::string::npos);
  for (const std::string& query : {std::string("body=%00"), std::string("body=a\0b", 8)}) {
    const Error nul = error_of(query);
    EXPECT_NE(nul.message.find("\"body\": value: a NUL byte"), std::string::npos) << nul.message;
    EXPECT_EQ(nul.field, "body");
  }

  const Error in_key = error_of("bo%Zdy=1");
  EXPECT_NE(in_key.message.find("\"bo%Zdy\""), std::string::npos) << in_key.message;
  EXPECT_NE(in_key.message.find("key"), std::string::npos) << in_key.message;
  EXPECT_EQ(in_key.field, "bo%Zdy") << "not decodable: as written";
  // A bad escape after a good pair still fails the whole query.
  EXPECT_EQ(error_of("local=127.0.0.1&body=x%").field, "body");
}

TEST(UriQuery, PiecesWithoutAKeyOrAnEqualsSignAreRefused) {
  const Error no_equals = error_of("unicast");
  EXPECT_NE(no_equals.message.find("\"unicast\""), std::string::npos) << no_equals.message;
  EXPECT_NE(no_equals.message.find("key=value"), std::string::npos) << no_equals.message;
  EXPECT_EQ(no_equals.field, "unicast");
  const Error no_key = error_of("=1");
  EXPECT_NE(no_key.message.find("empty key"), std::string::npos) << no_key.message;
}

TEST(UriQuery, DuplicateKeysAreRefusedNamingTheKey) {
  const Error e = error_of("body=a&unicast=1&body=b");
  EXPECT_NE(e.message.find("\"body\""), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("twice"), std::string::npos) << e.message;
  EXPECT_EQ(e.field, "body");
  EXPECT_EQ(error_of("body=a&b%6Fdy=b").field, "body") << "the same key once decoded";
  EXPECT_EQ(pairs("body=a&Body=b").size(), 2U) << "keys are case-sensitive";
}

}  // namespace
}  // namespace fbpf::core
