#include "panohead/perception/sources.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <vector>

#include "panohead/perception/detect_io.hpp"
#include "panohead/perception/frame_pairing.hpp"

namespace panohead::perception {
namespace fs = std::filesystem;

namespace {

std::string index_name(std::int64_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(index));
  return buf;
}

std::string seconds_text(std::int64_t ns) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(3);
  o << static_cast<double>(ns) * 1e-9 << " s";
  return o.str();
}

// Renderer spool (docs/render.md): follows DIR/times.csv, the commit point of each frame; only
// newline-terminated lines are taken, so every file of a listed frame is complete.
class SpoolSource final : public FrameSource {
 public:
  SpoolSource(const SourcesConfig& c, Log log, Clock clock) : dir_(c.spool), drop_late_(c.drop_late), poll_ns_(c.spool_poll_ns), log_(std::move(log)), clock_(std::move(clock)) {}

  std::optional<SourceFrame> next() override {
    read_times();
    if (pending_.empty()) return std::nullopt;
    if (drop_late_ && pending_.size() > 1) {
      log_("spool: " + std::to_string(pending_.size() - 1) + " late frame(s) skipped, up to " + pending_[pending_.size() - 2].name);
      const auto n = static_cast<std::int64_t>(pending_.size() - 1);
      counts_.dropped += n;
      counts_.skipped_pairs += n;
      pending_.erase(pending_.begin(), pending_.end() - 1);
    }
    const FramePair fp = pending_.front();
    pending_.pop_front();
    return decode_pair(fp, counts_, log_, clock_);
  }
  std::int64_t wait_hint_ns() const override { return pending_.empty() ? poll_ns_ : 0; }
  bool ended() const override { return false; }
  std::string end_reason() const override { return "never (spool)"; }
  std::string describe() const override { return "renderer spool " + dir_; }

  // imread of both PNGs; an undecodable one is reported and the pair skipped.
  static std::optional<SourceFrame> decode_pair(const FramePair& fp, SourceCounts& counts, const Log& log, const Clock& clock) {
    const std::int64_t t0 = clock();
    SourceFrame f;
    f.img1 = cv::imread(fp.path1, cv::IMREAD_COLOR);
    f.img3 = cv::imread(fp.path3, cv::IMREAD_COLOR);
    f.arrival_ns = clock();
    if (f.img1.empty() || f.img3.empty()) {
      log("frame " + fp.name + ": cannot decode " + (f.img1.empty() ? fp.path1 : fp.path3) + ", skipped");
      ++counts.corrupt;
      ++counts.skipped_pairs;
      return std::nullopt;
    }
    f.name = fp.name;
    f.stamp1_ns = f.stamp3_ns = f.stamp_ns = fp.stamp_ns;
    f.read_ms = static_cast<double>(f.arrival_ns - t0) * 1e-6;
    return f;
  }

 private:
  void read_times() {
    const std::string path = dir_ + "/times.csv";
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      if (!waiting_logged_) log_("spool: waiting for " + path);
      waiting_logged_ = true;
      return;
    }
    in.seekg(static_cast<std::streamoff>(offset_));
    std::string chunk((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::size_t start = 0;
    for (std::size_t nl; (nl = chunk.find('\n', start)) != std::string::npos; start = nl + 1) {
      std::string line = chunk.substr(start, nl - start);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      ++line_no_;
      const TimesLine t = parse_times_line(line);
      if (line_no_ == 1) {
        if (t.kind != TimesLine::Kind::kHeader) log_("spool: " + path + " line 1: expected header 'frame,stamp_s', got '" + line + "'");
        continue;
      }
      if (t.kind != TimesLine::Kind::kEntry) {
        const std::string why = t.kind == TimesLine::Kind::kBlank ? "blank" : t.kind == TimesLine::Kind::kHeader ? "header repeated" : t.error;
        log_("spool: " + path + " line " + std::to_string(line_no_) + ": malformed '" + line + "' (" + why + "), skipped");
        continue;
      }
      pending_.push_back({t.name, dir_ + "/cam1/" + t.name + ".png", dir_ + "/cam3/" + t.name + ".png", t.stamp_ns});
    }
    offset_ += start;  // a partial last line is read again next time
  }

  std::string dir_;
  bool drop_late_;
  std::int64_t poll_ns_;
  Log log_;
  Clock clock_;
  std::deque<FramePair> pending_;
  std::size_t offset_ = 0, line_no_ = 0;
  bool waiting_logged_ = false;
};

// Two PNG directories paired by file name (plan_sequence), delivered at `fps` like a camera.
class PngSequenceSource final : public FrameSource {
 public:
  PngSequenceSource(const SourcesConfig& c, Log log, Clock clock) : log_(std::move(log)), clock_(std::move(clock)) {
    SequencePlan plan;
    try {
      plan = plan_sequence(c.cam1, c.cam3, c.fps);
    } catch (const std::runtime_error& e) {
      throw SourceError(std::string("sources: ") + e.what());
    }
    for (const auto& p : plan.problems) log_("sources: " + p);
    pending_.assign(plan.pairs.begin(), plan.pairs.end());
    period_ns_ = std::llround(1e9 / c.fps);
    next_due_ns_ = clock_();
    log_("sources: image sequence, " + std::to_string(pending_.size()) + " frame pairs (times: " + plan.times_source + ")");
  }
  std::optional<SourceFrame> next() override {
    if (pending_.empty() || clock_() < next_due_ns_) return std::nullopt;
    const FramePair fp = pending_.front();
    pending_.pop_front();
    next_due_ns_ += period_ns_;
    return SpoolSource::decode_pair(fp, counts_, log_, clock_);
  }
  std::int64_t wait_hint_ns() const override { return std::max<std::int64_t>(0, next_due_ns_ - clock_()); }
  bool ended() const override { return pending_.empty(); }
  std::string end_reason() const override { return "end of the image sequence"; }
  std::string describe() const override { return "PNG image sequence"; }

 private:
  Log log_;
  Clock clock_;
  std::deque<FramePair> pending_;
  std::int64_t period_ns_ = 0, next_due_ns_ = 0;
};

enum class SpecKind { directory, file, device, stream };

struct Spec {
  SpecKind kind = SpecKind::file;
  std::string text, device_path;
  std::optional<int> device_index;
};

Spec classify(const std::string& role, const std::string& text) {
  Spec s;
  s.text = text;
  if (text.empty()) throw SourceError("sources." + role + " is empty");
  std::error_code ec;
  if (std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; }) && text.size() < 6) {
    s.kind = SpecKind::device;
    s.device_index = std::stoi(text);
    s.device_path = "/dev/video" + text;
  } else if (text.rfind("/dev/", 0) == 0) {
    s.kind = SpecKind::device;
    s.device_path = text;
  } else if (text.find("://") != std::string::npos || text.find('!') != std::string::npos) {
    s.kind = SpecKind::stream;
    return s;
  } else if (fs::is_directory(text, ec)) {
    s.kind = SpecKind::directory;
    return s;
  } else if (fs::exists(text, ec)) {
    s.kind = SpecKind::file;
    if (::access(text.c_str(), R_OK) != 0) throw SourceError(role + " '" + text + "': video file is not readable");
    return s;
  } else {
    throw SourceError(role + " '" + text + "': no such file, directory or device");
  }
  if (!fs::exists(s.device_path, ec)) throw SourceError(role + " '" + text + "': no such V4L2 device (" + s.device_path + " does not exist)");
  if (::access(s.device_path.c_str(), R_OK) != 0) throw SourceError(role + " '" + text + "': " + s.device_path + " is not readable (permissions)");
  return s;
}

// Two VideoCaptures, each frame stamped, paired by timestamp.
class VideoSource final : public FrameSource {
 public:
  VideoSource(const SourcesConfig& c, const Spec& s1, const Spec& s3, Log log, Clock clock)
      : pairer_({c.pair_tolerance_ns, c.pair_max_wait_ns}), tolerance_ns_(c.pair_tolerance_ns), log_(std::move(log)), clock_(std::move(clock)) {
    live_ = s1.kind != SpecKind::file;
    open(0, "cam1", s1, c.fps);
    open(1, "cam3", s3, c.fps);
    log_(std::string("sources: ") + describe() + "; stamps: " +
         (live_ ? "capture time (CLOCK_MONOTONIC when grab() returned)" : "the files' frame times (CAP_PROP_POS_MSEC), played at that pace") +
         ", paired within " + std::to_string(static_cast<double>(tolerance_ns_) * 1e-6) + " ms");
  }

  std::optional<SourceFrame> next() override {
    if (ready_.empty()) {
      if (streams_[0].ended && streams_[1].ended) {
        if (!finished_) handle(pairer_.finish());
        finished_ = true;
      } else if (live_) {
        grab_live();
      } else {
        grab_file();
      }
    }
    if (ready_.empty()) return std::nullopt;
    SourceFrame f = std::move(ready_.front());
    ready_.pop_front();
    return f;
  }
  std::int64_t wait_hint_ns() const override {
    if (!ready_.empty() || live_ || !held_) return 0;
    return std::max<std::int64_t>(0, due_ns(held_->stamp_ns) - clock_());
  }
  bool ended() const override { return finished_ && ready_.empty(); }
  std::string end_reason() const override { return live_ ? "the cameras stopped delivering frames" : "end of the video files"; }
  std::string describe() const override {
    return "VideoCapture cam1 '" + streams_[0].spec + "' (" + streams_[0].backend + "), cam3 '" + streams_[1].spec + "' (" + streams_[1].backend + ")";
  }

 private:
  struct Stream {
    cv::VideoCapture cap;
    std::string role, spec, backend;
    bool ended = false;
    std::int64_t frames = 0, failures = 0;
    std::optional<std::int64_t> last_stamp_ns;
  };
  struct Held {
    cv::Mat image;
    std::int64_t index = 0;
    double read_ms = 0;
  };
  struct Grabbed {
    int stream = 0;
    std::int64_t stamp_ns = 0;
  };

  void open(int i, const std::string& role, const Spec& s, double fps) {
    Stream& st = streams_[i];
    st.role = role;
    st.spec = s.text;
    bool ok = false;
    try {
      if (s.kind == SpecKind::device && s.device_index) ok = st.cap.open(*s.device_index, cv::CAP_V4L2);
      else if (s.kind == SpecKind::device) ok = st.cap.open(s.device_path, cv::CAP_V4L2);
      else ok = st.cap.open(s.text, cv::CAP_ANY);
    } catch (const cv::Exception& e) {
      throw SourceError(role + " '" + s.text + "': OpenCV VideoCapture failed: " + e.what());
    }
    if (!ok || !st.cap.isOpened())
      throw SourceError(role + " '" + s.text + "': OpenCV VideoCapture cannot open it" +
                        (s.kind == SpecKind::file ? " (not a video file any backend can read)" : s.kind == SpecKind::device ? " (V4L2 device busy or not a capture device)" : ""));
    st.backend = st.cap.getBackendName();
    if (s.kind == SpecKind::device && !st.cap.set(cv::CAP_PROP_FPS, fps)) log_("sources: " + role + ": the device refused fps " + std::to_string(fps) + "; using its own rate");
  }

  std::int64_t due_ns(std::int64_t stamp_ns) const { return wall0_ns_ + (stamp_ns - stamp0_ns_); }

  // Live: grab both cameras back to back (closest capture instants), then decode both.
  void grab_live() {
    std::optional<std::int64_t> stamps[2];
    for (int i = 0; i < 2; ++i) {
      Stream& st = streams_[i];
      if (st.ended) continue;
      if (st.cap.grab()) {
        stamps[i] = clock_();
        st.failures = 0;
      } else if (++st.failures == 1) {
        log_("sources: " + st.role + " '" + st.spec + "': grab failed; retrying");
      } else if (st.failures >= kMaxLiveFailures) {
        log_("sources: " + st.role + " '" + st.spec + "': " + std::to_string(st.failures) + " grabs failed in a row; stream ended");
        st.ended = true;
      }
    }
    for (int i = 0; i < 2; ++i)
      if (stamps[i]) retrieve_and_push(i, *stamps[i]);
  }

  // Files: read in stamp order (always the stream that is behind) and play at the files' pace.
  void grab_file() {
    if (!held_) {
      int s = -1;
      for (int i = 0; i < 2; ++i) {
        if (streams_[i].ended) continue;
        if (s < 0 || streams_[i].last_stamp_ns.value_or(INT64_MIN) < streams_[s].last_stamp_ns.value_or(INT64_MIN)) s = i;
      }
      Stream& st = streams_[s];
      if (!st.cap.grab()) {
        // A frame the decoder cannot read fails grab() too (FFmpeg then goes on with the next
        // one): before the file's frame count it is a corrupt frame, not the end.
        const double total = st.cap.get(cv::CAP_PROP_FRAME_COUNT);
        if (total > 0 && static_cast<double>(st.frames) < total) {
          ++counts_.corrupt;
          report(counts_.corrupt, st.role + " frame " + index_name(st.frames++) + ": cannot decode, skipped (corrupt)");
          return;
        }
        log_("sources: " + st.role + " '" + st.spec + "': end of file after " + std::to_string(st.frames) + " frames");
        st.ended = true;
        return;
      }
      const double pos_ms = st.cap.get(cv::CAP_PROP_POS_MSEC);
      const std::int64_t stamp = std::isfinite(pos_ms) ? std::llround(pos_ms * 1e6) : 0;
      if (!started_) {
        started_ = true;
        wall0_ns_ = clock_();
        stamp0_ns_ = stamp;
      }
      held_ = Grabbed{s, stamp};
    }
    if (clock_() < due_ns(held_->stamp_ns)) return;
    const Grabbed g = *held_;
    held_.reset();
    retrieve_and_push(g.stream, g.stamp_ns);
  }

  void retrieve_and_push(int i, std::int64_t stamp_ns) {
    Stream& st = streams_[i];
    const std::int64_t index = st.frames++;
    st.last_stamp_ns = stamp_ns;
    const std::int64_t t0 = clock_();
    Held h;
    h.index = index;
    bool ok = false;
    try {
      ok = st.cap.retrieve(h.image) && !h.image.empty();
    } catch (const cv::Exception&) {
      ok = false;
    }
    h.read_ms = static_cast<double>(clock_() - t0) * 1e-6;
    if (!ok) {
      ++counts_.corrupt;
      report(counts_.corrupt, st.role + " frame " + index_name(index) + " (" + seconds_text(stamp_ns) + "): cannot decode, skipped (corrupt)");
      return;
    }
    const std::uint64_t id = next_id_++;
    held_images_[id] = std::move(h);
    handle(pairer_.push(i == 0 ? 1 : 3, {stamp_ns, id}));
  }

  void handle(const std::vector<PairEvent>& events) {
    for (const PairEvent& e : events) {
      if (e.paired) {
        Held a = std::move(held_images_[e.cam1.id]), b = std::move(held_images_[e.cam3.id]);
        held_images_.erase(e.cam1.id);
        held_images_.erase(e.cam3.id);
        SourceFrame f;
        f.name = index_name(a.index);
        f.img1 = std::move(a.image);
        f.img3 = std::move(b.image);
        f.stamp1_ns = e.cam1.stamp_ns;
        f.stamp3_ns = e.cam3.stamp_ns;
        f.stamp_ns = e.cam1.stamp_ns + (e.cam3.stamp_ns - e.cam1.stamp_ns) / 2;
        f.arrival_ns = clock_();
        f.read_ms = a.read_ms + b.read_ms;
        ready_.push_back(std::move(f));
        continue;
      }
      const StampedRef& r = e.camera == 1 ? e.cam1 : e.cam3;
      const auto it = held_images_.find(r.id);
      const std::int64_t index = it != held_images_.end() ? it->second.index : -1;
      if (it != held_images_.end()) held_images_.erase(it);
      const std::string what = "cam" + std::to_string(e.camera) + " frame " + index_name(index) + " (" + seconds_text(r.stamp_ns) + "): ";
      const std::string other = e.camera == 1 ? "cam3" : "cam1";
      switch (e.issue) {
        case PairIssue::mismatched:
          ++counts_.mismatched;
          report(counts_.mismatched, what + "no " + other + " frame within " + std::to_string(tolerance_ns_ / 1'000'000) + " ms, skipped (mismatched)");
          break;
        case PairIssue::late:
          ++counts_.late;
          report(counts_.late, what + "older than a frame already paired, skipped (late)");
          break;
        case PairIssue::duplicate:
          ++counts_.duplicate;
          report(counts_.duplicate, what + "same stamp as an earlier frame, skipped (duplicate)");
          break;
      }
    }
  }

  // The first problems of each kind in full, then every 100th (a broken live stream must not flood the log).
  void report(std::int64_t count, const std::string& msg) {
    if (count <= 10 || count % 100 == 0) log_("sources: " + msg + (count == 10 ? " (further ones: every 100th)" : ""));
  }

  static constexpr std::int64_t kMaxLiveFailures = 30;
  Stream streams_[2];
  StampPairer pairer_;
  std::int64_t tolerance_ns_;
  Log log_;
  Clock clock_;
  bool live_ = false, started_ = false, finished_ = false;
  std::int64_t wall0_ns_ = 0, stamp0_ns_ = 0;
  std::optional<Grabbed> held_;
  std::map<std::uint64_t, Held> held_images_;
  std::uint64_t next_id_ = 1;
  std::deque<SourceFrame> ready_;
};

}  // namespace

std::unique_ptr<FrameSource> open_frame_source(const SourcesConfig& c, FrameSource::Log log, FrameSource::Clock clock) {
  if (!c.spool.empty()) return std::make_unique<SpoolSource>(c, std::move(log), std::move(clock));
  const Spec s1 = classify("cam1", c.cam1), s3 = classify("cam3", c.cam3);
  const bool dir1 = s1.kind == SpecKind::directory, dir3 = s3.kind == SpecKind::directory;
  if (dir1 && dir3) return std::make_unique<PngSequenceSource>(c, std::move(log), std::move(clock));
  if (dir1 || dir3)
    throw SourceError("sources: cam1 '" + c.cam1 + "' and cam3 '" + c.cam3 + "': one is a PNG directory, the other not; both must be directories, or both VideoCapture sources");
  if ((s1.kind == SpecKind::file) != (s3.kind == SpecKind::file))
    throw SourceError("sources: cam1 '" + c.cam1 + "' and cam3 '" + c.cam3 + "': one is a video file, the other a live device/stream; both must be the same kind (their stamps are not comparable)");
  return std::make_unique<VideoSource>(c, s1, s3, std::move(log), std::move(clock));
}

}  // namespace panohead::perception
