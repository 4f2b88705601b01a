#pragma once
// Frame sources of `vision_pc run` (issue #8 item 1): every frame pair comes with its stamps, and
// every frame that cannot be used is reported (log + counts) and skipped, never a crash.
//
// Backends behind one interface (FrameSource):
//   - renderer spool (docs/render.md): follows DIR/times.csv; both cameras of a line = one instant;
//   - two PNG directories: paired by file name (detect's contract), paced at `fps`;
//   - OpenCV VideoCapture, one per camera — V4L2 devices (index "0" or "/dev/videoN"), video files,
//     GStreamer pipelines ("... ! appsink") and URLs ("rtsp://..."). Stamps: a video file's own
//     frame time (CAP_PROP_POS_MSEC, the file is played at that pace); a live device or stream:
//     CLOCK_MONOTONIC (the clock passed in) when grab() returned, the capture time — the same clock
//     as the neck's joint states. The two cameras are paired by timestamp (StampPairer) within
//     pair_tolerance_ms.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>

namespace panohead::perception {

// A source that cannot be opened (missing device, unreadable file, ...): names it. Exit code 2.
class SourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SourcesConfig {
  std::string cam1 = "/dev/video0", cam3 = "/dev/video1";
  std::string spool;  // non-empty: the renderer spool, cam1/cam3 unused
  bool drop_late = false;
  std::int64_t spool_poll_ns = 20'000'000;
  std::int64_t pair_tolerance_ns = 40'000'000;
  std::int64_t pair_max_wait_ns = 500'000'000;
  double fps = 6.0;  // PNG directories without times.csv; requested from V4L2 devices
};

struct SourceFrame {
  std::string name;          // spool/PNG: the shared file stem; VideoCapture: cam1's frame number
  cv::Mat img1, img3;        // BGR
  std::int64_t stamp1_ns = 0, stamp3_ns = 0;
  std::int64_t stamp_ns = 0;    // the pair's time: midpoint of the two stamps
  std::int64_t arrival_ns = 0;  // the clock when the pair was complete
  double read_ms = 0;           // decode (imread / retrieve) of both images
};

// Frames skipped, cumulative: camera frames for VideoCapture sources, listed frame pairs for the
// spool and PNG directories (whose two images share one name). skipped_pairs: spool/PNG pairs that
// could not be decoded or were dropped, and pairs the pipeline refused; they count toward `--max-frames`.
struct SourceCounts {
  std::int64_t dropped = 0;     // spool drop_late: skipped because newer frames were pending
  std::int64_t late = 0;        // arrived out of order, older than a frame already paired
  std::int64_t duplicate = 0;   // same stamp twice in one camera's stream
  std::int64_t mismatched = 0;  // no frame of the other camera within pair_tolerance_ms
  std::int64_t corrupt = 0;     // undecodable, or refused by the pipeline (wrong size)
  std::int64_t skipped_pairs = 0;
};

class FrameSource {
 public:
  using Log = std::function<void(const std::string&)>;
  using Clock = std::function<std::int64_t()>;  // CLOCK_MONOTONIC ns
  virtual ~FrameSource() = default;

  // The next pair if one is ready now (nothing: not yet, or a frame was skipped). A live device
  // blocks here for at most about one frame period (VideoCapture::grab).
  virtual std::optional<SourceFrame> next() = 0;
  // How long the caller may wait (on DDS) before next() is worth calling.
  virtual std::int64_t wait_hint_ns() const = 0;
  // True once the source has nothing more (end of files / sequence); never for a spool.
  virtual bool ended() const = 0;
  virtual std::string end_reason() const = 0;
  virtual std::string describe() const = 0;

  const SourceCounts& counts() const { return counts_; }
  void note_corrupt_pair() {  // a pair the pipeline refused (e.g. wrong image size)
    ++counts_.corrupt;
    ++counts_.skipped_pairs;
  }

 protected:
  SourceCounts counts_;
};

// Opens the configured source; throws SourceError naming the device/file/directory.
std::unique_ptr<FrameSource> open_frame_source(const SourcesConfig& config, FrameSource::Log log, FrameSource::Clock clock);

}  // namespace panohead::perception
