#include "markerservo/source/stream_source.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>
#include <optional>
#include <string_view>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kDefaultFps = 30.0;
constexpr std::string_view kGstPrefix = "gst:";
/// What a pipeline without an appsink gets appended: the newest frame only, in a format
/// OpenCV takes.
constexpr std::string_view kAppsinkTail = " ! videoconvert ! appsink drop=true max-buffers=1";

bool starts_with(const std::string& s, std::string_view prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

int milliseconds(double seconds) {
  return static_cast<int>(std::clamp(std::lround(seconds * 1000), 1L, 24L * 3600 * 1000));
}

void check_options(const StreamOptions& o, const std::string& shown) {
  const auto positive = [&](const char* name, double value) {
    if (!(std::isfinite(value) && value > 0)) {
      throw Error(
          fmt::format("{}: stream option {} = {:g}: must be a number > 0", shown, name, value));
    }
  };
  positive("open_timeout_s", o.open_timeout_s);
  positive("read_timeout_s", o.read_timeout_s);
  positive("backoff_first_s", o.backoff_first_s);
  positive("backoff_max_s", o.backoff_max_s);
  if (o.backoff_max_s < o.backoff_first_s) {
    throw Error(
        fmt::format("{}: stream option backoff_max_s = {:g}: must be >= backoff_first_s "
                    "({:g})",
                    shown, o.backoff_max_s, o.backoff_first_s));
  }
  if (!(std::isfinite(o.max_outage_s) && o.max_outage_s >= 0)) {
    throw Error(
        fmt::format("{}: stream option max_outage_s = {:g}: must be a number >= 0 (0: no "
                    "limit)",
                    shown, o.max_outage_s));
  }
}

/// A network stream or a GStreamer pipeline, read on a thread of its own that keeps the
/// newest frame only, and reopened with back-off when it drops.
class StreamSource final : public FrameSource {
 public:
  StreamSource(const std::string& spec, const StreamOptions& options)
      : shown_(hide_passwords(spec)), options_(options) {
    check_options(options_, shown_);
    const bool gst = starts_with(spec, kGstPrefix);
    api_ = gst ? cv::CAP_GSTREAMER : cv::CAP_FFMPEG;
    backend_ = gst ? "GStreamer" : "FFmpeg";
    if (gst) {
      target_ = spec.substr(kGstPrefix.size());
      const auto first = target_.find_first_not_of(" \t");
      if (first == std::string::npos) {
        throw Error(fmt::format(
            "{}: an empty pipeline; e.g. gst:videotestsrc ! videoconvert ! appsink", shown_));
      }
      if (target_.find("appsink") == std::string::npos) target_ += kAppsinkTail;
    } else {
      target_ = spec;
    }
    if (!cv::videoio_registry::hasBackend(api_)) {
      throw Error(fmt::format("{}: this OpenCV has no {} backend, which {} need", shown_, backend_,
                              gst ? "gst: pipelines" : "network streams"));
    }
    if (!open_capture()) {
      throw Failure(
          gst ? fmt::format("{}: cannot start this GStreamer pipeline (is every element "
                            "installed? gst-inspect-1.0 lists them, gst-launch-1.0 tries a "
                            "pipeline)",
                            shown_)
              : fmt::format("{}: cannot open this stream through FFmpeg within {:g} s (is the "
                            "address right, is the camera on and reachable, does it serve a "
                            "video FFmpeg reads?)",
                            shown_, options_.open_timeout_s));
    }
    // A live stream has no length (the backends say a negative count); a file served over
    // HTTP or read by a pipeline has one, and read as a stream it would lose frames and play
    // again after its end.
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    if (count >= 1 && count < 1e9) {
      throw Error(fmt::format("{}: a recorded video of {:.0f} frames, not a live stream: {}",
                              shown_, count,
                              gst ? "read the file itself" : "download it and give the file"));
    }
    std::optional<cv::Mat> first = read_usable();
    if (!first) {
      throw Failure(fmt::format("{}: opened, but no frame {} within {:g} s", shown_,
                                skipped_pending_ > 0 ? "that converts to BGR 8-bit came" : "came",
                                options_.read_timeout_s));
    }
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    fps_ = fps > 0 && fps <= 1000 ? fps : kDefaultFps;
    size_ = first->size();
    publish(std::move(*first));
    reader_ = std::thread([this] { read_loop(); });
  }

  ~StreamSource() override {
    interrupt();
    reader_.join();  // an FFmpeg read or open ends within its timeout
  }

  StreamSource(const StreamSource&) = delete;
  StreamSource& operator=(const StreamSource&) = delete;

  std::optional<cv::Mat> next() override {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return latest_.has_value() || interrupted_ || ended_; });
    for (; skipped_pending_ > 0; --skipped_pending_) count_skipped();
    if (interrupted_ || !latest_) return std::nullopt;
    cv::Mat frame = std::move(*latest_);
    latest_.reset();
    captured_ = latest_at_;
    return frame;
  }

  double fps() const override { return fps_; }
  cv::Size size() const override { return size_; }
  std::string description() const override {
    return fmt::format("stream {} ({}x{}, {}, frame age from its arrival)", shown_, size_.width,
                       size_.height, backend_);
  }
  std::optional<int> frame_count() const override { return std::nullopt; }
  Clock::time_point capture_time() const override { return captured_; }
  bool live() const override { return true; }

  void interrupt() override {
    {
      const std::lock_guard lock(mutex_);
      interrupted_ = true;
    }
    stop_.store(true);
    changed_.notify_all();
  }

 private:
  bool open_capture() {
    if (api_ == cv::CAP_FFMPEG) {
      const std::vector<int> params{
          cv::CAP_PROP_OPEN_TIMEOUT_MSEC, milliseconds(options_.open_timeout_s),
          cv::CAP_PROP_READ_TIMEOUT_MSEC, milliseconds(options_.read_timeout_s)};
      return capture_.open(target_, api_, params) && capture_.isOpened();
    }
    return capture_.open(target_, api_) && capture_.isOpened();
  }

  /// The next frame that converts to BGR 8-bit, nullopt when a read fails; the others are
  /// counted as skipped.
  std::optional<cv::Mat> read_usable() {
    cv::Mat raw;  // a new buffer for every frame: the one handed out is never written again
    while (!stop_.load() && capture_.read(raw)) {
      if (std::optional<cv::Mat> frame = to_bgr8(raw)) return frame;
      note_skipped();
      raw = cv::Mat();
    }
    return std::nullopt;
  }

  void note_skipped() {
    const std::lock_guard lock(mutex_);
    ++skipped_pending_;
  }

  void publish(cv::Mat frame) {
    const Clock::time_point now = Clock::now();
    {
      const std::lock_guard lock(mutex_);
      latest_ = std::move(frame);
      latest_at_ = now;
    }
    changed_.notify_all();
  }

  void say(const std::string& message) const {
    if (options_.report) options_.report(fmt::format("{}: {}", shown_, message));
  }

  /// Waits `seconds` [s] or until interrupted; true when interrupted.
  bool wait_interrupted(double seconds) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(seconds),
                             [&] { return interrupted_; });
  }

  /// The reader's thread: frames while the stream delivers them, reconnection attempts
  /// while it does not.
  void read_loop() {
    bool down = false;             // no frame since a drop
    Clock::time_point down_since;  // the drop
    int attempts = 0;              // reconnection attempts since the drop
    bool size_said = false;        // this connection's other size was said
    while (!stop_.load()) {
      if (capture_.isOpened()) {
        const Clock::time_point asked = Clock::now();
        if (std::optional<cv::Mat> frame = read_usable()) {
          if (frame->size() != size_) {
            note_skipped();
            if (!size_said) {
              say(fmt::format("frames are now {}x{}, not {}x{} as when it opened: skipped",
                              frame->cols, frame->rows, size_.width, size_.height));
            }
            size_said = true;
            continue;
          }
          publish(std::move(*frame));
          if (down) {
            say(fmt::format("reconnected after {:.1f} s ({} attempt{})", seconds_since(down_since),
                            attempts, attempts == 1 ? "" : "s"));
          }
          down = false;
          attempts = 0;
          continue;
        }
        if (stop_.load()) break;
        const double silent = seconds_since(asked);
        capture_.release();
        size_said = false;
        {
          // A frame from before the drop is never handed out after it.
          const std::lock_guard lock(mutex_);
          latest_.reset();
        }
        // FFmpeg's read gives up after its timeout; a read that fails sooner met the end.
        const bool timed_out = api_ == cv::CAP_FFMPEG && silent >= 0.9 * options_.read_timeout_s;
        const double wait =
            reconnect_delay_s(attempts + 1, options_.backoff_first_s, options_.backoff_max_s);
        if (!down) {
          down = true;
          down_since = Clock::now();
          say(fmt::format("dropped ({}); reconnecting in {:g} s",
                          timed_out ? fmt::format("no frame for {:.1f} s", silent)
                                    : std::string("the stream ended"),
                          wait));
        } else {
          say(fmt::format("attempt {} opened the stream, but {}; next in {:g} s", attempts,
                          timed_out ? fmt::format("no frame came for {:.1f} s", silent)
                                    : std::string("it ended before a frame"),
                          wait));
        }
      }
      if (!down) {
        down = true;
        down_since = Clock::now();
      }
      double wait =
          reconnect_delay_s(attempts + 1, options_.backoff_first_s, options_.backoff_max_s);
      if (options_.max_outage_s > 0) {
        wait = std::min(wait, std::max(0.0, options_.max_outage_s - seconds_since(down_since)));
      }
      if (wait_interrupted(wait)) break;
      if (options_.max_outage_s > 0 && seconds_since(down_since) >= options_.max_outage_s) {
        say(fmt::format("down for {:.1f} s, the most allowed ({:g} s): the stream ends",
                        seconds_since(down_since), options_.max_outage_s));
        {
          const std::lock_guard lock(mutex_);
          ended_ = true;
        }
        changed_.notify_all();
        break;
      }
      ++attempts;
      if (!open_capture()) {
        say(fmt::format(
            "reconnection attempt {} failed (down {:.1f} s); next in {:g} s", attempts,
            seconds_since(down_since),
            reconnect_delay_s(attempts + 1, options_.backoff_first_s, options_.backoff_max_s)));
      }
    }
    capture_.release();
  }

  std::string shown_;   // the spec with its passwords hidden, for messages
  std::string target_;  // what the backend opens: the URL, or the pipeline with its appsink
  StreamOptions options_;
  cv::VideoCaptureAPIs api_ = cv::CAP_FFMPEG;
  const char* backend_ = "FFmpeg";
  cv::VideoCapture capture_;  // the reader thread's once it runs
  double fps_ = kDefaultFps;
  cv::Size size_;
  Clock::time_point captured_;  // of the frame next() handed out last

  std::atomic<bool> stop_{false};  // interrupted: the reader ends
  std::mutex mutex_;
  std::condition_variable changed_;  // a frame, the end or an interruption
  std::optional<cv::Mat> latest_;    // the newest frame, not yet handed out
  Clock::time_point latest_at_;      // when it arrived
  bool interrupted_ = false;
  bool ended_ = false;       // down longer than max_outage_s
  int skipped_pending_ = 0;  // frames the reader skipped, not yet counted by next()
  std::thread reader_;
};

}  // namespace

bool is_stream_spec(const std::string& spec) {
  for (const std::string_view prefix : {"rtsp://", "rtsps://", "http://", "https://"}) {
    if (starts_with(spec, prefix)) return true;
  }
  return starts_with(spec, kGstPrefix);
}

std::string hide_passwords(const std::string& text) {
  std::string out = text;
  for (std::size_t at = out.find("://"); at != std::string::npos; at = out.find("://", at + 3)) {
    const std::size_t start = at + 3;
    std::size_t end = out.find_first_of("/?# \t\"'", start);
    if (end == std::string::npos) end = out.size();
    const std::size_t user_end = out.rfind('@', end == 0 ? 0 : end - 1);
    if (user_end == std::string::npos || user_end < start) continue;
    const std::size_t colon = out.find(':', start);
    if (colon >= user_end) continue;
    out.replace(colon + 1, user_end - colon - 1, "***");
  }
  for (const std::string_view key : {"user-pw=", "proxy-pw="}) {
    for (std::size_t at = out.find(key); at != std::string::npos; at = out.find(key, at + 1)) {
      const std::size_t start = at + key.size();
      std::size_t end = out.find_first_of(" \t!", start);
      if (end == std::string::npos) end = out.size();
      out.replace(start, end - start, "***");
    }
  }
  return out;
}

double reconnect_delay_s(int attempt, double first_s, double max_s) {
  const int doublings = std::clamp(attempt - 1, 0, 60);
  return std::min(max_s, first_s * std::ldexp(1.0, doublings));
}

std::unique_ptr<FrameSource> open_stream_source(const std::string& spec,
                                                const StreamOptions& options) {
  return std::make_unique<StreamSource>(spec, options);
}

}  // namespace markerservo
