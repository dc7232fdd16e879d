// file:// and images:// through the same interface, on files the test writes.
#include "drivers/camera/video_file_camera.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include "drivers/camera/capture_thread.hpp"
#include "drivers/camera/open_camera.hpp"

namespace fbpf::drivers::camera {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t kTimeoutNs = 2'000'000'000;

cv::Mat picture(int k) {
  cv::Mat m(48, 64, CV_8U);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x)
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(x + y + 9 * k);
  }
  return m;
}

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("fbpf-cam-files-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write_images(int n) {
    for (int k = 0; k < n; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%03d.png", k);
      ASSERT_TRUE(cv::imwrite((dir_ / name).string(), picture(k)));
    }
  }
  // A file in the directory that is not an image (or not one OpenCV reads).
  void write_text(const char* name, const char* text) const { std::ofstream(dir_ / name) << text; }
  fs::path dir_;
};

std::unique_ptr<Camera> started(const std::string& uri) {
  auto c = open_camera(uri);
  EXPECT_TRUE(c) << (c ? "" : c.error().message);
  if (!c) return nullptr;
  auto s = (*c)->start();
  EXPECT_TRUE(s) << (s ? "" : s.error().message);
  return s ? std::move(*c) : nullptr;
}

TEST_F(Files, ImageSequenceAsFastAsAskedThenTheEnd) {
  write_images(5);
  auto camera = started("images://" + (dir_ / "*.png").string() + "?rate=0");
  ASSERT_TRUE(camera);
  EXPECT_EQ(camera->format().width_px, 64);
  EXPECT_EQ(camera->format().height_px, 48);
  std::int64_t first_t = 0;
  for (int k = 0; k < 5; ++k) {
    FrameView v;
    ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
    EXPECT_EQ(v.sequence, static_cast<std::uint64_t>(k));
    if (k == 0) first_t = v.t_ns;
    // Nominal timestamps: 30 Hz for images.
    EXPECT_EQ(v.t_ns - first_t, k * (1'000'000'000LL / 30));
    const cv::Mat got(v.height_px, v.width_px, CV_8U, const_cast<std::uint8_t*>(v.luma),
                      static_cast<std::size_t>(v.stride_bytes));
    EXPECT_EQ(cv::norm(got, picture(k), cv::NORM_INF), 0.0) << "frame " << k;
    camera->release(v);
  }
  FrameView v;
  EXPECT_EQ(camera->next(v, kTimeoutNs), Status::kEndOfStream);
}

// The capture loop on its own thread: every frame it publishes reaches the consumer through the
// pool in order (newest-frame policy: some may be superseded, never reordered), pixels intact,
// and the thread ends by itself at the end of the sequence.
TEST_F(Files, CaptureThreadPublishesFramesUntilTheEnd) {
  write_images(6);
  auto camera = started("images://" + dir_.string() + "?rate=0");
  ASSERT_TRUE(camera);
  auto capture = CaptureThread::start(*camera, {.thread = {.name = "capture-test"}});
  ASSERT_TRUE(capture) << capture.error().message;
  EXPECT_FALSE((*capture)->report().realtime());
  std::int64_t last_sequence = -1;
  int taken = 0;
  for (int wait = 0; wait < 200 && last_sequence < 5; ++wait) {
    core::rt::FrameHandle h = camera->frames()->take_newest_wait(kTimeoutNs / 100);
    if (!h) continue;
    const FrameView v =
        from_meta(h.meta(), reinterpret_cast<const std::uint8_t*>(h.data().data()), h.index());
    EXPECT_GT(static_cast<std::int64_t>(v.sequence), last_sequence);
    last_sequence = static_cast<std::int64_t>(v.sequence);
    EXPECT_EQ(v.luma[0], picture(static_cast<int>(v.sequence)).at<std::uint8_t>(0, 0));
    ++taken;
  }
  EXPECT_GE(taken, 1);
  for (int wait = 0; wait < 2000 && !(*capture)->ended(); ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE((*capture)->ended());
  EXPECT_EQ((*capture)->last_status(), Status::kEndOfStream);
  (*capture)->stop();
  // Each image was either captured or refused by a full pool (the consumer held its slots).
  const Stats stats = camera->stats();
  EXPECT_EQ(stats.frames + stats.pool_exhausted, 6U);
  EXPECT_TRUE(last_sequence == 5 || stats.pool_exhausted > 0)
      << "the last frame captured is never superseded";
  // The same in the common device shape.
  const auto status = device_status(*camera, (*capture)->last_status(), "images://dir", 1);
  EXPECT_EQ(status.state, platform::DeviceState::kFailed);
  EXPECT_EQ(status.counters.items, stats.frames);
  EXPECT_TRUE(status.has_error);
  EXPECT_EQ(status.error_code, static_cast<int>(Status::kEndOfStream));
  EXPECT_EQ(device_status(*camera, Status::kFrame, "images://dir", 1).state,
            platform::DeviceState::kStreaming);
}

TEST_F(Files, ADirectoryLoopsWhenAsked) {
  write_images(3);
  auto camera = started("images://" + dir_.string() + "?rate=0&loop=1");
  ASSERT_TRUE(camera);
  for (int k = 0; k < 7; ++k) {
    FrameView v;
    ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
    EXPECT_EQ(v.sequence, static_cast<std::uint64_t>(k));
    EXPECT_EQ(v.luma[0], picture(k % 3).at<std::uint8_t>(0, 0));
    camera->release(v);
  }
}

TEST_F(Files, PacedSourceSupersedesWhatASlowConsumerMissed) {
  write_images(40);
  auto camera = started("images://" + dir_.string() + "?rate=100");
  ASSERT_TRUE(camera);
  FrameView v;
  ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
  camera->release(v);
  // At least 10 frame periods pass (sleep never returns early).
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
  EXPECT_GE(v.sequence, 10U);
  EXPECT_EQ(camera->stats().superseded, v.sequence - 1);
  EXPECT_EQ(v.luma[0], picture(static_cast<int>(v.sequence)).at<std::uint8_t>(0, 0));
  camera->release(v);
}

TEST_F(Files, UnreadableAndMisSizedImagesAreCountedAndSkipped) {
  write_images(2);
  write_text("frame_001x.png", "not a png");
  ASSERT_TRUE(
      cv::imwrite((dir_ / "frame_002.png").string(), cv::Mat(10, 10, CV_8U, cv::Scalar(1))));
  auto camera = started("images://" + dir_.string() + "?rate=0");
  ASSERT_TRUE(camera);
  int frames = 0;
  FrameView v;
  while (camera->next(v, kTimeoutNs) == Status::kFrame) {
    ++frames;
    camera->release(v);
  }
  EXPECT_EQ(frames, 2);
  EXPECT_EQ(camera->stats().bad_frames, 2U);
}

TEST_F(Files, ADirectoryHoldsEveryImageKindAndColourBecomesGreyByOpenCvsWeights) {
  cv::Mat colour(48, 64, CV_8UC3);
  for (int y = 0; y < colour.rows; ++y) {
    for (int x = 0; x < colour.cols; ++x) {
      colour.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<std::uint8_t>(3 * x), static_cast<std::uint8_t>(4 * y),
                    static_cast<std::uint8_t>(x + y));
    }
  }
  cv::Mat deep;
  picture(1).convertTo(deep, CV_16U, 256.0);
  ASSERT_TRUE(cv::imwrite((dir_ / "a.png").string(), colour));
  ASSERT_TRUE(cv::imwrite((dir_ / "b.PGM").string(), picture(2)));
  ASSERT_TRUE(cv::imwrite((dir_ / "c.tif").string(), deep));
  write_text("d.txt", "not an image");
  auto camera = started("images://" + dir_.string() + "?rate=0");
  ASSERT_TRUE(camera);
  auto* files = dynamic_cast<VideoFileCamera*>(camera.get());
  ASSERT_NE(files, nullptr);
  ASSERT_EQ(files->files().size(), 3U);  // not d.txt
  EXPECT_EQ(fs::path(files->files()[1]).filename(), "b.PGM");
  EXPECT_DOUBLE_EQ(camera->format().source_rate_hz, VideoFileCamera::kImagesRateHz);
  cv::Mat expected;
  cv::cvtColor(colour, expected, cv::COLOR_BGR2GRAY);
  for (const cv::Mat& want : {expected, picture(2), picture(1)}) {
    FrameView v;
    ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
    const cv::Mat got(v.height_px, v.width_px, CV_8U, const_cast<std::uint8_t*>(v.luma),
                      static_cast<std::size_t>(v.stride_bytes));
    EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0) << v.sequence;
    camera->release(v);
  }
  EXPECT_EQ(camera->stats().bad_frames, 0U);
}

TEST_F(Files, ASkippedImageIsNamedInTheLastError) {
  write_images(1);
  write_text("frame_001.png", "not a png");
  auto camera = started("images://" + dir_.string() + "?rate=0");
  ASSERT_TRUE(camera);
  FrameView v;
  ASSERT_EQ(camera->next(v, kTimeoutNs), Status::kFrame);
  camera->release(v);
  EXPECT_EQ(camera->next(v, kTimeoutNs), Status::kEndOfStream);
  EXPECT_EQ(camera->stats().bad_frames, 1U);
  EXPECT_NE(std::string(camera->last_error()).find("frame_001.png: cannot read image"),
            std::string::npos)
      << camera->last_error();
}

TEST_F(Files, VideoClipThroughOpenCv) {
  const std::string clip = (dir_ / "clip.avi").string();
  {
    cv::VideoWriter writer(clip, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                           cv::Size(64, 48), false);
    if (!writer.isOpened()) GTEST_SKIP() << "this OpenCV cannot write an MJPG AVI";
    for (int k = 0; k < 10; ++k)
      writer.write(picture(k));
  }
  auto camera = started("file://" + clip + "?rate=0");
  ASSERT_TRUE(camera);
  EXPECT_DOUBLE_EQ(camera->format().rate_hz, 0.0);
  EXPECT_DOUBLE_EQ(camera->format().source_rate_hz, 25.0);  // the clip's own, though not paced
  int frames = 0;
  FrameView v;
  while (camera->next(v, kTimeoutNs) == Status::kFrame) {
    const cv::Mat got(v.height_px, v.width_px, CV_8U, const_cast<std::uint8_t*>(v.luma),
                      static_cast<std::size_t>(v.stride_bytes));
    EXPECT_LT(cv::norm(got, picture(frames), cv::NORM_L1) / (64 * 48), 6.0) << frames;
    EXPECT_EQ(v.sequence, static_cast<std::uint64_t>(frames));
    ++frames;
    camera->release(v);
  }
  EXPECT_EQ(frames, 10);
  // The clip's own rate when none is asked.
  auto own = started("file://" + clip);
  ASSERT_TRUE(own);
  EXPECT_DOUBLE_EQ(own->format().rate_hz, 25.0);
}

TEST_F(Files, MissingSourcesAreClearErrors) {
  auto a = open_camera("images://" + (dir_ / "none" / "*.png").string());
  ASSERT_TRUE(a);
  auto sa = (*a)->start();
  ASSERT_FALSE(sa);
  EXPECT_NE(sa.error().message.find("no files match"), std::string::npos);
  auto b = open_camera("file://" + (dir_ / "missing.mp4").string());
  ASSERT_TRUE(b);
  EXPECT_FALSE((*b)->start());
}

}  // namespace
}  // namespace fbpf::drivers::camera
