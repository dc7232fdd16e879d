// The MCAP writer allocates nothing per message after warm-up (docs/flight-log.md §2): the
// daemon's log thread writes ~400 messages a second through it.
#include <string>

#include <gtest/gtest.h>

#include "core/log/mcap_writer.hpp"
#include "tests/support/alloc_counter.hpp"

namespace fbpf::core::log {
namespace {

TEST(McapWriterAllocations, SteadyStateAllocatesNothingPerMessage) {
  McapWriter w({.library = "fbpf test", .chunk_reserve_bytes = 64 * 1024});
  const std::uint16_t a = w.add_channel(0, "/a", "json");
  const std::uint16_t b = w.add_channel(0, "/b", "json");
  const std::string payload(120, 'x');
  std::uint64_t t = 0;
  auto one_chunk = [&] {
    for (int i = 0; i < 200; ++i) {
      w.add_message(i % 3 == 0 ? b : a, t, t, payload);
      t += 1000;
    }
  };
  one_chunk();  // warm-up: the chunk, the indexes and the output grow to their size
  w.close_chunk();
  w.clear_pending();
  const std::uint64_t before = test::new_count();
  one_chunk();
  EXPECT_EQ(test::new_count() - before, 0U);
  w.close_chunk();
  EXPECT_LE(test::new_count() - before, 2U);  // one chunk index (and its offsets)
}

}  // namespace
}  // namespace fbpf::core::log
