// The flight log's MCAP writer and reader (core/log): a round trip, a file cut at every byte,
// damaged CRCs, lengths and bytes (docs/flight-log.md §2).
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/log/crc32.hpp"
#include "core/log/mcap_format.hpp"
#include "core/log/mcap_reader.hpp"
#include "core/log/mcap_writer.hpp"

namespace fbpf::core::log {
namespace {

std::vector<std::uint8_t> take(McapWriter& w, std::vector<std::uint8_t>& file) {
  const auto p = w.pending();
  file.insert(file.end(), p.begin(), p.end());
  w.clear_pending();
  return file;
}

struct Written {
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint64_t> chunk_starts;   // file offset of each chunk record
  std::vector<std::size_t> messages_before;  // messages in the chunks before each
  std::uint64_t data_end = 0;                // where Data End starts
};

// Three chunks of 5 messages on two channels, then the summary.
Written three_chunks() {
  Written out;
  McapWriter w({.profile = "", .library = "fbpf test"});
  const std::uint16_t schema =
      w.add_schema("fbpf.Pose", std::string(kJsonSchemaEncoding), R"({"type":"object"})");
  const std::uint16_t pose = w.add_channel(schema, "/pose", kJsonMessageEncoding, {{"unit", "m"}});
  const std::uint16_t raw = w.add_channel(0, "/raw", "", {});
  std::uint64_t t = 1'000'000'000;
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 5; ++i) {
      const std::string m = R"({"x":)" + std::to_string(c * 5 + i) + "}";
      w.add_message(i % 2 == 0 ? pose : raw, t, t + 1, m);
      t += 10'000'000;
    }
    out.messages_before.push_back(static_cast<std::size_t>(c) * 5);
    out.chunk_starts.push_back(w.bytes());
    w.close_chunk();
  }
  out.data_end = w.bytes();
  w.finish();
  take(w, out.bytes);
  return out;
}

TEST(Crc32, KnownValue) {
  const std::string s = "123456789";  // the CRC-32 check value (IEEE 802.3): 0xCBF43926
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32({p, s.size()}), 0xCBF43926U);
  EXPECT_EQ(crc32({p + 4, s.size() - 4}, crc32({p, 4})), 0xCBF43926U);
  EXPECT_EQ(crc32({}), 0U);
}

TEST(Mcap, RoundTrip) {
  const Written w = three_chunks();
  auto file = read_mcap(w.bytes);
  ASSERT_TRUE(file.has_value()) << file.error().message;
  EXPECT_TRUE(file->complete) << file->end_note;
  EXPECT_EQ(file->library, "fbpf test");
  ASSERT_EQ(file->schemas.size(), 1U);
  EXPECT_EQ(file->schemas[0].id, 1);
  EXPECT_EQ(file->schemas[0].encoding, "jsonschema");
  EXPECT_EQ(file->schemas[0].data, R"({"type":"object"})");
  ASSERT_EQ(file->channels.size(), 2U);
  EXPECT_EQ(file->channels[0].topic, "/pose");
  EXPECT_EQ(file->channels[0].message_encoding, "json");
  ASSERT_EQ(file->channels[0].metadata.size(), 1U);
  EXPECT_EQ(file->channels[0].metadata[0].second, "m");
  EXPECT_EQ(file->channels[1].schema_id, 0);
  EXPECT_EQ(file->chunks, 3U);
  ASSERT_EQ(file->messages.size(), 15U);
  std::uint32_t pose_seq = 0, raw_seq = 0;
  for (std::size_t i = 0; i < file->messages.size(); ++i) {
    const McapMessage& m = file->messages[i];
    EXPECT_EQ(m.data, R"({"x":)" + std::to_string(i) + "}");
    EXPECT_EQ(m.log_time_ns, 1'000'000'000U + i * 10'000'000U);
    EXPECT_EQ(m.publish_time_ns, m.log_time_ns + 1);
    EXPECT_EQ(m.sequence, m.channel_id == 0 ? pose_seq++ : raw_seq++);
  }
  // The bytes end with the magic.
  EXPECT_EQ(0, std::memcmp(w.bytes.data() + w.bytes.size() - 8, kMcapMagic.data(), 8));
}

TEST(Mcap, EmptyFileIsComplete) {
  McapWriter w({.library = "fbpf test"});
  w.finish();
  std::vector<std::uint8_t> bytes;
  take(w, bytes);
  auto file = read_mcap(bytes);
  ASSERT_TRUE(file.has_value()) << file.error().message;
  EXPECT_TRUE(file->complete);
  EXPECT_TRUE(file->messages.empty());
  EXPECT_EQ(w.chunk_count(), 0U);
}

// A file cut at any byte of the last chunk (its record and its message indexes) and of what
// follows still reads, with every message of the chunks before it.
TEST(Mcap, CutInsideTheLastChunkKeepsTheEarlierChunks) {
  const Written w = three_chunks();
  for (std::uint64_t cut = w.chunk_starts[2]; cut < w.data_end; ++cut) {
    const std::span<const std::uint8_t> head(w.bytes.data(), static_cast<std::size_t>(cut));
    auto file = read_mcap(head);
    ASSERT_TRUE(file.has_value()) << "cut at " << cut << ": " << file.error().message;
    EXPECT_FALSE(file->complete);
    EXPECT_FALSE(file->end_note.empty());
    EXPECT_GE(file->messages.size(), 10U) << "cut at " << cut;
    EXPECT_GE(file->chunks, 2U);
  }
}

// Cut anywhere after the magic: never an error, and the messages only grow with the cut.
TEST(Mcap, CutAnywhereReadsAPrefix) {
  const Written w = three_chunks();
  std::size_t last = 0;
  for (std::size_t cut = kMcapMagic.size(); cut < w.bytes.size(); ++cut) {
    auto file = read_mcap(std::span<const std::uint8_t>(w.bytes.data(), cut));
    ASSERT_TRUE(file.has_value()) << "cut at " << cut << ": " << file.error().message;
    EXPECT_FALSE(file->complete) << "cut at " << cut;
    EXPECT_GE(file->messages.size(), last);
    last = file->messages.size();
  }
  EXPECT_EQ(last, 15U);
  EXPECT_FALSE(read_mcap(std::span<const std::uint8_t>(w.bytes.data(), 4)).has_value());
}

TEST(Mcap, DamagedChunkIsACrcError) {
  Written w = three_chunks();
  // A byte of the second chunk's first message payload ('{' of {"x":5}).
  const std::string needle = R"({"x":5})";
  auto it = std::search(w.bytes.begin(), w.bytes.end(), needle.begin(), needle.end());
  ASSERT_NE(it, w.bytes.end());
  *(it + 5) = '9';
  auto file = read_mcap(w.bytes);
  ASSERT_FALSE(file.has_value());
  EXPECT_NE(file.error().message.find("CRC"), std::string::npos) << file.error().message;
  EXPECT_NE(file.error().message.find("at byte " + std::to_string(w.chunk_starts[1])),
            std::string::npos)
      << file.error().message;
}

TEST(Mcap, DamagedSummaryIsACrcError) {
  Written w = three_chunks();
  // The summary's copy of the channel topic.
  const std::string needle = "/raw";
  auto it = std::find_end(w.bytes.begin(), w.bytes.end(), needle.begin(), needle.end());
  ASSERT_GT(static_cast<std::uint64_t>(it - w.bytes.begin()), w.data_end);
  *(it + 1) = 'x';
  auto file = read_mcap(w.bytes);
  ASSERT_FALSE(file.has_value());
  EXPECT_NE(file.error().message.find("summary's CRC"), std::string::npos) << file.error().message;
}

TEST(Mcap, BadMagicIsAnError) {
  Written w = three_chunks();
  w.bytes[1] = 'X';
  auto file = read_mcap(w.bytes);
  ASSERT_FALSE(file.has_value());
  EXPECT_NE(file.error().message.find("magic"), std::string::npos);
}

TEST(Mcap, StringLengthPastTheRecordIsAnError) {
  McapWriter w({.library = "fbpf test"});
  std::vector<std::uint8_t> bytes;
  take(w, bytes);
  const std::uint64_t schema_at = bytes.size();
  (void)w.add_schema("s", "jsonschema", "{}");
  take(w, bytes);
  // The schema's name length (after opcode, length, id) says 1000 bytes.
  bytes[schema_at + 9 + 2] = 0xE8;
  bytes[schema_at + 9 + 3] = 0x03;
  auto file = read_mcap(bytes);
  ASSERT_FALSE(file.has_value());
  EXPECT_NE(file.error().message.find("Schema at byte " + std::to_string(schema_at)),
            std::string::npos)
      << file.error().message;
}

TEST(Mcap, MessageOnAnUnknownChannelIsAnError) {
  McapWriter w({.library = "fbpf test"});
  (void)w.add_channel(0, "/a", "json");
  w.add_message(0, 1, 1, std::string_view("{}"));
  w.close_chunk();
  std::vector<std::uint8_t> bytes;
  take(w, bytes);
  // Renumber the channel record's id to 7: the message's channel 0 is then unknown.
  const std::size_t channel_at = kMcapMagic.size() + 9 + 8 + std::string("fbpf test").size();
  ASSERT_EQ(bytes[channel_at], static_cast<std::uint8_t>(McapOpcode::kChannel));
  bytes[channel_at + 9] = 7;
  auto file = read_mcap(bytes);
  ASSERT_FALSE(file.has_value());
  EXPECT_NE(file.error().message.find("channel 0"), std::string::npos) << file.error().message;
}

// Every byte of the file overwritten, one at a time, with each of a few values: an error or a
// file, never a crash (ASan watches the reads).
TEST(Mcap, DamagedBytesNeverCrash) {
  const Written w = three_chunks();
  std::size_t errors = 0;
  for (std::size_t i = 0; i < w.bytes.size(); ++i) {
    for (const std::uint8_t v : {std::uint8_t{0x00}, std::uint8_t{0xFF}, std::uint8_t{0x7F}}) {
      std::vector<std::uint8_t> bad = w.bytes;
      if (bad[i] == v) {
        continue;
      }
      bad[i] = v;
      auto file = read_mcap(bad);
      if (!file) {
        ++errors;
        EXPECT_FALSE(file.error().message.empty());
      }
    }
  }
  EXPECT_GT(errors, w.bytes.size());  // most damage is caught (by a CRC, at the least)
}

}  // namespace
}  // namespace fbpf::core::log
