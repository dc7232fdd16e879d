#include "drivers/camera/options.hpp"

#include <gtest/gtest.h>

#include "drivers/camera/open_camera.hpp"

namespace fbpf::drivers::camera {
namespace {

TEST(CameraUri, SplitsSchemePathAndQuery) {
  auto u = parse_uri("v4l2:///dev/v4l/by-id/usb-grabber-video-index0?field=top&buffers=6");
  ASSERT_TRUE(u);
  EXPECT_EQ(u->scheme, "v4l2");
  EXPECT_EQ(u->path, "/dev/v4l/by-id/usb-grabber-video-index0");
  EXPECT_EQ(u->query, "field=top&buffers=6");
  auto f = parse_uri("file://clip.mp4");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->path, "clip.mp4");
  EXPECT_FALSE(parse_uri("/dev/video0"));
  EXPECT_FALSE(parse_uri("v4l2://"));
}

TEST(CameraUri, QueryOverridesOptions) {
  Options o;
  ASSERT_TRUE(
      apply_query("field=alternate&buffers=6&std=pal&input=1&format=grey&rate=0&loop=1", o));
  EXPECT_EQ(o.field, Field::kAlternate);
  EXPECT_EQ(o.buffers, 6);
  EXPECT_EQ(o.standard, VideoStandard::kPal);
  EXPECT_EQ(o.input, 1);
  EXPECT_EQ(o.format, FormatChoice::kGrey);
  EXPECT_EQ(o.rate_hz, 0.0);
  EXPECT_TRUE(o.loop);
}

TEST(CameraUri, BadQueriesNameTheKey) {
  for (const char* q : {"colour=1", "buffers=x", "buffers=1", "field=odd", "rate=nan", "loop=2",
                        "width", "slots=1000"}) {
    Options o;
    auto r = apply_query(q, o);
    EXPECT_FALSE(r) << q;
  }
  Options o;
  auto r = apply_query("colour=1", o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("colour"), std::string::npos);
}

TEST(CameraUri, QueryIsPercentDecoded) {
  Options o;
  ASSERT_TRUE(apply_query("format=gr%65y&rate=%32%35", o));
  EXPECT_EQ(o.format, FormatChoice::kGrey);
  EXPECT_EQ(o.rate_hz, 25.0);
}

TEST(CameraUri, BadEscapesAndDuplicatesNameTheKey) {
  for (const char* q :
       {"buffers=%G1", "buffers=6%", "buffers=6&buffers=8", "buffers", "buffers="}) {
    Options o;
    const auto r = apply_query(q, o);
    ASSERT_FALSE(r) << q;
    EXPECT_EQ(r.error().field, "buffers") << q << ": " << r.error().message;
    EXPECT_EQ(r.error().message.rfind("camera URI: ", 0), 0U) << r.error().message;
  }
}

TEST(OpenCamera, UnknownSchemeIsAnError) {
  auto c = open_camera("rtsp://host/stream");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("unknown scheme"), std::string::npos);
}

}  // namespace
}  // namespace fbpf::drivers::camera
