// open_frame_source with real OpenCV VideoCapture on MJPG/AVI files written here with
// cv::VideoWriter (no mock of VideoCapture), and the open errors (missing, unreadable, not a video).
#include <gtest/gtest.h>
#include <time.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "panohead/perception/sources.hpp"

namespace panohead::perception {
namespace {
namespace fs = std::filesystem;

constexpr std::int64_t kMs = 1'000'000;

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("panohead_video_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

// Frame k: a textured image whose mean brightness encodes k (survives MJPG compression).
cv::Mat frame_image(int k, cv::Size size) {
  cv::Mat img(size, CV_8UC3);
  cv::RNG rng(static_cast<std::uint64_t>(k) + 1);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(40));
  img += cv::Scalar::all(10 + 10 * k);
  return img;
}
int frame_number(const cv::Mat& img) { return static_cast<int>(std::lround((cv::mean(img)[0] - 30.0) / 10.0)); }

void write_video(const std::string& path, double fps, int frames, cv::Size size, int every = 1) {
  cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, size);
  ASSERT_TRUE(w.isOpened()) << "cv::VideoWriter cannot write MJPG/AVI " << path;
  for (int k = 0; k < frames; ++k) w.write(frame_image(k / every, size));
}

// A configuration reading the pair of videos every test writes: dir/cam1.avi and dir/cam3.avi.
SourcesConfig video_pair(const TempDir& dir) {
  SourcesConfig c;
  c.cam1 = dir.file("cam1.avi");
  c.cam3 = dir.file("cam3.avi");
  return c;
}

struct Collected {
  std::vector<SourceFrame> frames;
  std::vector<std::string> log;
};

// Runs a source to its end with a clock that advances 40 ms per reading (no real waiting).
Collected drain(const SourcesConfig& c) {
  Collected out;
  std::int64_t fake_ns = 0;
  auto src = open_frame_source(c, [&](const std::string& m) { out.log.push_back(m); }, [&] { return fake_ns += 40 * kMs; });
  for (int guard = 0; !src->ended() && guard < 10000; ++guard)
    if (auto f = src->next()) out.frames.push_back(std::move(*f));
  EXPECT_TRUE(src->ended());
  EXPECT_EQ(src->end_reason(), "end of the video files");
  return out;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

TEST(PerceptionSourcesVideo, TwoFilesAtTheSameRatePairEveryFrameWithTheFilesFrameTimes) {
  TempDir dir;
  const cv::Size size(160, 120);
  write_video(dir.file("cam1.avi"), 6.0, 8, size);
  write_video(dir.file("cam3.avi"), 6.0, 8, size);
  SourcesConfig c = video_pair(dir);
  const Collected got = drain(c);
  ASSERT_EQ(got.frames.size(), 8u) << joined(got.log);
  for (int k = 0; k < 8; ++k) {
    const SourceFrame& f = got.frames[static_cast<std::size_t>(k)];
    EXPECT_NEAR(static_cast<double>(f.stamp1_ns), k * 1e9 / 6.0, 1e6) << k;  // CAP_PROP_POS_MSEC
    EXPECT_EQ(f.stamp1_ns, f.stamp3_ns);
    EXPECT_EQ(f.stamp_ns, f.stamp1_ns);
    EXPECT_EQ(f.name, cv::format("%06d", k));
    EXPECT_EQ(f.img1.size(), size);
    EXPECT_EQ(f.img3.size(), size);
    EXPECT_EQ(frame_number(f.img1), k);
    EXPECT_EQ(frame_number(f.img3), k);
  }
}

TEST(PerceptionSourcesVideo, FasterCameraFramesWithoutPartnerAreCountedAndSkipped) {
  TempDir dir;
  const cv::Size size(160, 120);
  write_video(dir.file("cam1.avi"), 6.0, 6, size);
  write_video(dir.file("cam3.avi"), 12.0, 12, size, 2);  // frame 2k shows k, frame 2k+1 repeats it
  SourcesConfig c = video_pair(dir);
  c.pair_tolerance_ns = 40 * kMs;  // the odd cam3 frames are 83 ms from any cam1 frame
  std::int64_t fake_ns = 0;
  std::vector<std::string> log;
  auto src = open_frame_source(c, [&](const std::string& m) { log.push_back(m); }, [&] { return fake_ns += 40 * kMs; });
  std::vector<SourceFrame> frames;
  for (int guard = 0; !src->ended() && guard < 10000; ++guard)
    if (auto f = src->next()) frames.push_back(std::move(*f));
  ASSERT_EQ(frames.size(), 6u) << joined(log);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frame_number(frames[k].img1), static_cast<int>(k));
    EXPECT_EQ(frame_number(frames[k].img3), static_cast<int>(k));  // cam3 frame 2k
    EXPECT_LE(std::abs(frames[k].stamp1_ns - frames[k].stamp3_ns), 1 * kMs);
  }
  EXPECT_EQ(src->counts().mismatched, 6);
  EXPECT_EQ(src->counts().corrupt + src->counts().late + src->counts().duplicate, 0);
  EXPECT_NE(joined(log).find("cam3 frame 000001 (0.083 s): no cam1 frame within 40 ms, skipped (mismatched)"), std::string::npos) << joined(log);
}

TEST(PerceptionSourcesVideo, ShorterFileLeavesTheLongerOnesTailMismatchedAndTheRunEnds) {
  TempDir dir;
  const cv::Size size(160, 120);
  write_video(dir.file("cam1.avi"), 6.0, 8, size);
  write_video(dir.file("cam3.avi"), 6.0, 5, size);
  SourcesConfig c = video_pair(dir);
  std::int64_t fake_ns = 0;
  std::vector<std::string> log;
  auto src = open_frame_source(c, [&](const std::string& m) { log.push_back(m); }, [&] { return fake_ns += 40 * kMs; });
  int pairs = 0;
  for (int guard = 0; !src->ended() && guard < 10000; ++guard) pairs += src->next() ? 1 : 0;
  EXPECT_TRUE(src->ended());
  EXPECT_EQ(pairs, 5);
  EXPECT_EQ(src->counts().mismatched, 3);
  EXPECT_NE(joined(log).find("cam3 '" + c.cam3 + "': end of file after 5 frames"), std::string::npos) << joined(log);
}

TEST(PerceptionSourcesVideo, FilesArePlayedAtTheirOwnPace) {
  TempDir dir;
  write_video(dir.file("cam1.avi"), 10.0, 6, cv::Size(64, 48));
  write_video(dir.file("cam3.avi"), 10.0, 6, cv::Size(64, 48));
  SourcesConfig c = video_pair(dir);
  auto src = open_frame_source(c, [](const std::string&) {}, monotonic_ns);
  const std::int64_t t0 = monotonic_ns();
  std::vector<std::int64_t> arrivals;
  for (int guard = 0; !src->ended() && guard < 100000; ++guard) {
    if (auto f = src->next()) arrivals.push_back(f->arrival_ns - t0);
    else ::usleep(static_cast<useconds_t>(std::min<std::int64_t>(src->wait_hint_ns(), 5 * kMs) / 1000));
  }
  ASSERT_EQ(arrivals.size(), 6u);
  // Frame k (100 ms apart) is not delivered before its time; the last one needs the next frame
  // (or the end of the files) to be settled.
  for (std::size_t k = 0; k < arrivals.size(); ++k) EXPECT_GE(arrivals[k], static_cast<std::int64_t>(k) * 100 * kMs - 5 * kMs) << k;
}

TEST(PerceptionSourcesVideo, CorruptFrameInAFileIsReportedAndSkippedNotACrash) {
  TempDir dir;
  const cv::Size size(160, 120);
  write_video(dir.file("cam1.avi"), 6.0, 8, size);
  write_video(dir.file("cam3.avi"), 6.0, 8, size);
  // Destroy the JPEG of cam3's frame 3: overwrite its SOI marker and the bytes after it.
  std::string bytes;
  {
    std::ifstream in(dir.file("cam3.avi"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::vector<std::size_t> soi;
  for (std::size_t i = 0; i + 2 < bytes.size(); ++i)
    if (static_cast<unsigned char>(bytes[i]) == 0xFF && static_cast<unsigned char>(bytes[i + 1]) == 0xD8 && static_cast<unsigned char>(bytes[i + 2]) == 0xFF) soi.push_back(i);
  ASSERT_EQ(soi.size(), 8u) << "expected one JPEG per frame in the MJPG AVI";
  for (std::size_t i = soi[3]; i < soi[3] + 600 && i < soi[4]; ++i) bytes[i] = static_cast<char>(0x55);
  {
    std::ofstream out(dir.file("cam3.avi"), std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  SourcesConfig c = video_pair(dir);
  std::int64_t fake_ns = 0;
  std::vector<std::string> log;
  auto src = open_frame_source(c, [&](const std::string& m) { log.push_back(m); }, [&] { return fake_ns += 40 * kMs; });
  std::vector<int> numbers;
  for (int guard = 0; !src->ended() && guard < 10000; ++guard)
    if (auto f = src->next()) {
      EXPECT_EQ(frame_number(f->img1), frame_number(f->img3));
      numbers.push_back(frame_number(f->img1));
    }
  // FFmpeg fails grab() on that frame and goes on with the next: cam3's frame 3 is corrupt, cam1's
  // frame 3 then has no partner; everything else is paired.
  EXPECT_EQ(numbers, (std::vector<int>{0, 1, 2, 4, 5, 6, 7})) << joined(log);
  EXPECT_EQ(src->counts().corrupt, 1) << joined(log);
  EXPECT_EQ(src->counts().mismatched, 1) << joined(log);
  EXPECT_NE(joined(log).find("cam3 frame 000003: cannot decode, skipped (corrupt)"), std::string::npos) << joined(log);
  EXPECT_NE(joined(log).find("cam1 frame 000003 (0.500 s): no cam3 frame within 40 ms, skipped (mismatched)"), std::string::npos) << joined(log);
}

TEST(PerceptionSourcesVideo, MissingUnreadableOrInvalidSourcesAreClearErrorsNamingThem) {
  TempDir dir;
  write_video(dir.file("ok.avi"), 6.0, 2, cv::Size(64, 48));
  auto error_of = [](const std::string& cam1, const std::string& cam3) -> std::string {
    SourcesConfig c;
    c.cam1 = cam1;
    c.cam3 = cam3;
    try {
      open_frame_source(c, [](const std::string&) {}, monotonic_ns);
    } catch (const SourceError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(error_of(dir.file("missing.avi"), dir.file("ok.avi")), "cam1 '" + dir.file("missing.avi") + "': no such file, directory or device");
  EXPECT_EQ(error_of(dir.file("ok.avi"), "/dev/video77"), "cam3 '/dev/video77': no such V4L2 device (/dev/video77 does not exist)");
  EXPECT_EQ(error_of("77", dir.file("ok.avi")), "cam1 '77': no such V4L2 device (/dev/video77 does not exist)");
  {
    std::ofstream(dir.file("notes.avi")) << "this is not a video\n";
  }
  EXPECT_NE(error_of(dir.file("ok.avi"), dir.file("notes.avi")).find("cam3 '" + dir.file("notes.avi") + "': OpenCV VideoCapture cannot open it"), std::string::npos);
  fs::create_directories(dir.file("pngs"));
  EXPECT_NE(error_of(dir.file("pngs"), dir.file("ok.avi")).find("one is a PNG directory, the other not"), std::string::npos);
  EXPECT_EQ(error_of("", dir.file("ok.avi")), "sources.cam1 is empty");
}

TEST(PerceptionSourcesVideo, UnreadableFileIsAClearError) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: file permissions do not stop reading, so 'unreadable' cannot be staged";
  TempDir dir;
  write_video(dir.file("locked.avi"), 6.0, 2, cv::Size(64, 48));
  fs::permissions(dir.file("locked.avi"), fs::perms::none);
  SourcesConfig c;
  c.cam1 = dir.file("locked.avi");
  c.cam3 = dir.file("locked.avi");
  try {
    open_frame_source(c, [](const std::string&) {}, monotonic_ns);
    FAIL() << "opened an unreadable file";
  } catch (const SourceError& e) {
    EXPECT_EQ(std::string(e.what()), "cam1 '" + dir.file("locked.avi") + "': video file is not readable");
  }
}

std::string gst_test_source(int buffers, int fps) {
  return "videotestsrc num-buffers=" + std::to_string(buffers) + " is-live=true ! video/x-raw,width=160,height=120,framerate=" +
         std::to_string(fps) + "/1 ! videoconvert ! appsink";
}

// A live source for real without a camera: GStreamer's videotestsrc (is-live: grab() waits for each
// frame like a camera does), opened through the same VideoCapture path as a GStreamer camera.
TEST(PerceptionSourcesVideo, LiveGstreamerStreamsAreStampedWithCaptureTimeAndPaired) {
  SourcesConfig c;
  c.cam1 = gst_test_source(12, 10);
  c.cam3 = gst_test_source(4, 10);  // cam3 stops after 4 frames: cam1's later frames have no partner
  std::vector<std::string> log;
  std::unique_ptr<FrameSource> src;
  try {
    src = open_frame_source(c, [&](const std::string& m) { log.push_back(m); }, monotonic_ns);
  } catch (const SourceError& e) {
    GTEST_SKIP() << "OpenCV has no usable GStreamer backend/videotestsrc here: " << e.what();
  }
  const std::int64_t t0 = monotonic_ns();
  std::vector<SourceFrame> frames;
  for (int guard = 0; !src->ended() && guard < 1000 && monotonic_ns() - t0 < 20'000'000'000; ++guard)
    if (auto f = src->next()) frames.push_back(std::move(*f));
  const std::int64_t t1 = monotonic_ns();
  ASSERT_TRUE(src->ended()) << joined(log);
  EXPECT_EQ(src->end_reason(), "the cameras stopped delivering frames");
  EXPECT_NE(joined(log).find("stamps: capture time (CLOCK_MONOTONIC when grab() returned)"), std::string::npos) << joined(log);
  // Both cameras grabbed back to back: their capture times are milliseconds apart, on this clock.
  ASSERT_GE(frames.size(), 3u) << joined(log);
  EXPECT_LE(frames.size(), 4u);
  for (const auto& f : frames) {
    EXPECT_GE(f.stamp1_ns, t0);
    EXPECT_LE(f.stamp1_ns, t1);
    EXPECT_LE(std::abs(f.stamp1_ns - f.stamp3_ns), c.pair_tolerance_ns);
    EXPECT_EQ(f.img1.size(), cv::Size(160, 120));
  }
  for (std::size_t k = 1; k < frames.size(); ++k) EXPECT_GT(frames[k].stamp1_ns - frames[k - 1].stamp1_ns, 50 * kMs);  // 10 fps
  // cam1's frames after cam3 ended are reported, not paired, not lost silently.
  EXPECT_GE(src->counts().mismatched, 12 - 4) << joined(log);
  EXPECT_EQ(src->counts().mismatched + static_cast<std::int64_t>(frames.size()) * 2, 12 + 4) << joined(log);
}

TEST(PerceptionSourcesVideo, V4l2DeviceDeliversStampedFrames) {
  if (!fs::exists("/dev/video0") || !fs::exists("/dev/video1"))
    GTEST_SKIP() << "no V4L2 devices /dev/video0 and /dev/video1 on this host (no camera, no v4l2loopback module): live capture untested here";
  SourcesConfig c;
  c.cam1 = "/dev/video0";
  c.cam3 = "/dev/video1";
  c.pair_tolerance_ns = 100 * kMs;
  auto src = open_frame_source(c, [](const std::string&) {}, monotonic_ns);
  const std::int64_t t0 = monotonic_ns();
  std::optional<SourceFrame> f;
  while (!f && monotonic_ns() - t0 < 5'000'000'000) f = src->next();
  ASSERT_TRUE(f) << "no frame pair within 5 s";
  EXPECT_GE(f->stamp1_ns, t0);  // capture time on CLOCK_MONOTONIC
  EXPECT_FALSE(f->img1.empty());
}

}  // namespace
}  // namespace panohead::perception
