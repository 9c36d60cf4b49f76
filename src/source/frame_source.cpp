#include "markerservo/source/frame_source.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/source/stream_source.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;

constexpr double kDefaultFps = 30.0;
constexpr std::array<const char*, 10> kImageExtensions{".png",  ".jpg", ".jpeg", ".bmp", ".tif",
                                                       ".tiff", ".ppm", ".pgm",  ".pnm", ".webp"};

bool is_image_file(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::find(kImageExtensions.begin(), kImageExtensions.end(), ext) != kImageExtensions.end();
}

using Clock = std::chrono::steady_clock;

/// A frame as read, with the capture time its source knows (a camera's), else nullopt.
struct ReadFrame {
  cv::Mat image;
  std::optional<Clock::time_point> captured;
};

/// A source that decodes its first frame up front, so that opening fails with a clear
/// message instead of the first read, and hands it out first. Frames without a capture time
/// of their own are stamped by a PlaybackClock.
class PrimedSource : public FrameSource {
 public:
  std::optional<cv::Mat> next() final {
    std::optional<ReadFrame> frame;
    if (pending_) {
      frame = std::move(pending_);
      pending_.reset();
    } else {
      frame = read_frame();
    }
    if (!frame) return std::nullopt;
    captured_ = frame->captured ? *frame->captured : playback_.capture_time(handed_out_, fps());
    ++handed_out_;
    return std::move(frame->image);
  }
  Clock::time_point capture_time() const final { return captured_; }

 protected:
  /// Decodes the first frame; false when there is none. Call from the derived constructor.
  bool prime() {
    pending_ = read_frame();
    return pending_.has_value();
  }
  [[nodiscard]] cv::Size first_size() const {
    return pending_ ? pending_->image.size() : cv::Size();
  }

 private:
  virtual std::optional<ReadFrame> read_frame() = 0;
  std::optional<ReadFrame> pending_;
  PlaybackClock playback_;
  int handed_out_ = 0;
  Clock::time_point captured_;
};

/// A source read through cv::VideoCapture: frames not convertible to BGR 8-bit are skipped
/// and counted; a failed read (end of file, an unplugged or stalled camera) ends the
/// sequence, never a retry loop.
class CaptureSource : public PrimedSource {
 protected:
  cv::VideoCapture capture_;

 private:
  /// The capture time of the frame just read, when the backend knows it.
  virtual std::optional<Clock::time_point> read_time() { return std::nullopt; }

  std::optional<ReadFrame> read_frame() final {
    cv::Mat raw;
    while (capture_.read(raw)) {
      if (std::optional<cv::Mat> frame = to_bgr8(raw)) return ReadFrame{*frame, read_time()};
      count_skipped();
    }
    return std::nullopt;
  }
};

class VideoSource final : public CaptureSource {
 public:
  explicit VideoSource(const std::string& spec) : spec_(spec) {
    // FFmpeg reads every common container; OpenCV's own reader covers Motion JPEG .avi
    // without it. Other backends (GStreamer) are left out: on a file that is not a video
    // they print pages of warnings before giving up.
    std::vector<cv::VideoCaptureAPIs> apis;
    for (const cv::VideoCaptureAPIs api : {cv::CAP_FFMPEG, cv::CAP_OPENCV_MJPEG}) {
      if (cv::videoio_registry::hasBackend(api)) apis.push_back(api);
    }
    if (apis.empty()) apis.push_back(cv::CAP_ANY);
    for (const cv::VideoCaptureAPIs api : apis) {
      if (capture_.open(spec, api) && capture_.isOpened()) break;
    }
    if (!capture_.isOpened()) throw Error(fmt::format("{}: cannot open this video", spec));
    // The first frame is read now, so that a file which opens but holds nothing decodable
    // is an error of open_source, not an empty sequence.
    if (!prime()) {
      throw Error(fmt::format("{}: no frame of this video can be decoded", spec));
    }
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    fps_ = fps > 0 && fps <= 1000 ? fps : kDefaultFps;
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    if (count >= 1 && count < 1e9) count_ = static_cast<int>(count);
    size_ = first_size();
  }

  double fps() const override { return fps_; }
  cv::Size size() const override { return size_; }
  std::string description() const override {
    return fmt::format("video {} ({}x{}, {:g} fps)", spec_, size_.width, size_.height, fps_);
  }
  std::optional<int> frame_count() const override { return count_; }

 private:
  std::string spec_;
  double fps_ = kDefaultFps;
  std::optional<int> count_;
  cv::Size size_;
};

/// A cv::VideoCapture's properties behind CaptureProperties.
class VideoCaptureProperties final : public CaptureProperties {
 public:
  explicit VideoCaptureProperties(cv::VideoCapture& capture) : capture_(capture) {}
  bool set(int id, double value) override { return capture_.set(id, value); }
  double get(int id) const override { return capture_.get(id); }

 private:
  cv::VideoCapture& capture_;
};

/// A V4L2 camera: a device index ("0") or a device node ("/dev/video0").
class CameraSource final : public CaptureSource {
 public:
  CameraSource(const std::string& spec, const CaptureOptions& options) : spec_(spec) {
    const bool index =
        std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    const bool opened =
        index ? capture_.open(std::stoi(spec), cv::CAP_V4L2) : capture_.open(spec, cv::CAP_V4L2);
    if (!opened || !capture_.isOpened()) {
      throw Failure(
          fmt::format("{}: cannot open this camera through V4L2 (is it plugged in, is {} "
                      "readable, is another program using it?)",
                      spec, index ? "/dev/video" + spec : spec));
    }
    if (options.width > 0) capture_.set(cv::CAP_PROP_FRAME_WIDTH, options.width);
    if (options.height > 0) capture_.set(cv::CAP_PROP_FRAME_HEIGHT, options.height);
    if (options.fps > 0) capture_.set(cv::CAP_PROP_FPS, options.fps);
    VideoCaptureProperties properties(capture_);
    controls_ = describe_controls(apply_camera_controls(properties, options.controls));
    if (!prime()) {
      throw Failure(fmt::format("{}: the camera opened but delivers no frame", spec));
    }
    stamped_ = driver_stamps_;
    const double fps = capture_.get(cv::CAP_PROP_FPS);
    fps_ = fps > 0 && fps <= 1000 ? fps : kDefaultFps;
    size_ = first_size();
  }

  double fps() const override { return fps_; }
  cv::Size size() const override { return size_; }
  std::string description() const override {
    return fmt::format("camera {} ({}x{}, {:g} fps, frame age from {}){}{}", spec_, size_.width,
                       size_.height, fps_,
                       stamped_ ? "the driver's timestamps"
                                : "the read: the driver's timestamps are not on the monotonic "
                                  "clock, frames the camera buffers look fresh",
                       controls_.empty() ? "" : "; controls: ", controls_);
  }
  std::optional<int> frame_count() const override { return std::nullopt; }
  bool live() const override { return true; }

 private:
  // The driver's timestamp of the buffer just dequeued; the time of the read only for a
  // driver whose stamps are not CLOCK_MONOTONIC ones (then a camera's buffering is not seen).
  std::optional<Clock::time_point> read_time() override {
    const Clock::time_point now = Clock::now();
    const std::optional<Clock::time_point> t =
        steady_time_from_v4l2_ms(capture_.get(cv::CAP_PROP_POS_MSEC), now);
    driver_stamps_ = t.has_value();
    return t ? *t : now;
  }

  std::string spec_;
  std::string controls_;  // what the driver made of the configured controls
  bool driver_stamps_ = false;
  bool stamped_ = false;  // the first frame had a usable driver timestamp
  double fps_ = kDefaultFps;
  cv::Size size_;
};

class ImageSequence final : public PrimedSource {
 public:
  ImageSequence(const std::string& spec, std::vector<fs::path> files)
      : spec_(spec), files_(std::move(files)) {
    if (!prime()) {
      throw Error(fmt::format("{}: none of its {} images can be decoded", spec, files_.size()));
    }
    size_ = first_size();
  }

  double fps() const override { return kDefaultFps; }
  cv::Size size() const override { return size_; }
  std::string description() const override {
    return fmt::format("{} images {} ({}x{})", files_.size(), spec_, size_.width, size_.height);
  }
  std::optional<int> frame_count() const override { return static_cast<int>(files_.size()); }

 private:
  std::optional<ReadFrame> read_frame() override {
    while (index_ < files_.size()) {
      // IMREAD_UNCHANGED keeps 16-bit and alpha images as they are; to_bgr8 converts them.
      const cv::Mat raw = cv::imread(files_[index_++].string(), cv::IMREAD_UNCHANGED);
      if (std::optional<cv::Mat> frame = to_bgr8(raw)) return ReadFrame{*frame, std::nullopt};
      count_skipped();
    }
    return std::nullopt;
  }

  std::string spec_;
  std::vector<fs::path> files_;
  std::size_t index_ = 0;
  cv::Size size_;
};

/// The files of a printf pattern with one %d, %Nd or %0Nd conversion, from 0 (or 1) on.
std::vector<fs::path> pattern_files(const std::string& spec) {
  const std::size_t percent = spec.find('%');
  std::size_t i = percent + 1;
  const bool zero = i < spec.size() && spec[i] == '0';
  std::size_t width = 0;
  while (i < spec.size() && std::isdigit(static_cast<unsigned char>(spec[i])) != 0) {
    width = 10 * width + static_cast<std::size_t>(spec[i] - '0');
    ++i;
  }
  if (i >= spec.size() || spec[i] != 'd' || width > 12 ||
      spec.find('%', i + 1) != std::string::npos) {
    throw Error(fmt::format(
        "{}: an image pattern needs exactly one %d, %Nd or %0Nd, e.g. frame_%06d.png", spec));
  }
  const std::string prefix = spec.substr(0, percent);
  const std::string suffix = spec.substr(i + 1);
  const auto name = [&](int n) {
    return fs::path(prefix +
                    (zero ? fmt::format("{:0{}d}", n, width) : fmt::format("{:{}d}", n, width)) +
                    suffix);
  };
  int n = fs::exists(name(0)) ? 0 : 1;
  std::vector<fs::path> files;
  for (; fs::exists(name(n)); ++n) files.push_back(name(n));
  if (files.empty()) {
    throw Error(
        fmt::format("{}: neither {} nor {} exists", spec, name(0).string(), name(1).string()));
  }
  return files;
}

std::vector<fs::path> folder_files(const std::string& spec) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(spec, ec)) {
    if (e.is_regular_file() && is_image_file(e.path())) files.push_back(e.path());
  }
  if (ec) throw Error(fmt::format("{}: cannot list this folder ({})", spec, ec.message()));
  if (files.empty()) {
    throw Error(
        fmt::format("{}: no images in this folder ({})", spec, fmt::join(kImageExtensions, ", ")));
  }
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return files;
}

}  // namespace

std::optional<cv::Mat> to_bgr8(const cv::Mat& image) {
  if (image.empty() || image.dims != 2) return std::nullopt;
  const int channels = image.channels();
  if (channels != 1 && channels != 3 && channels != 4) return std::nullopt;
  cv::Mat eight;
  switch (image.depth()) {
    case CV_8U:
      eight = image;
      break;
    case CV_16U:
      image.convertTo(eight, CV_8U, 1.0 / 257.0);
      break;
    case CV_32F:
    case CV_64F:
      image.convertTo(eight, CV_8U, 255.0);
      break;
    default:
      return std::nullopt;
  }
  if (channels == 3) return eight;
  cv::Mat bgr;
  cv::cvtColor(eight, bgr, channels == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
  return bgr;
}

std::optional<Clock::time_point> steady_time_from_v4l2_ms(double pos_msec, Clock::time_point now) {
  // A monotonic stamp is never after the moment it is read; the comparison also turns away
  // NaN and values whose conversion would overflow.
  const double now_ms = std::chrono::duration<double, std::milli>(now.time_since_epoch()).count();
  if (!(pos_msec > 0 && pos_msec <= now_ms)) return std::nullopt;
  const Clock::time_point t(std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double, std::milli>(pos_msec)));
  return std::min(t, now);
}

std::chrono::steady_clock::time_point PlaybackClock::capture_time(int index, double fps) {
  const Clock::time_point now = Clock::now();
  if (!start_) start_ = now;
  const auto due = *start_ + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(index / fps));
  return std::min(due, now);
}

bool is_camera_spec(const std::string& spec) {
  const bool index =
      !spec.empty() && spec.size() <= 3 &&
      std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
  return index || spec.rfind("/dev/video", 0) == 0;
}

std::unique_ptr<FrameSource> open_source(const std::string& spec, const CaptureOptions& capture) {
  if (spec.rfind("synth:", 0) == 0) {
    // Rendering is the simulation layer's (markerservo::sim), above this one.
    throw Error(
        fmt::format("{}: synthetic footage is opened by open_input (markerservo/synth/"
                    "synth_source.hpp), not open_source",
                    spec));
  }
  if (is_stream_spec(spec)) return open_stream_source(spec, capture.stream);
  if (is_camera_spec(spec)) return std::make_unique<CameraSource>(spec, capture);
  if (spec.empty()) throw Error("\"\": names no video, folder, image pattern or synth:");
  if (spec.find('%') != std::string::npos && !fs::exists(spec)) {
    return std::make_unique<ImageSequence>(spec, pattern_files(spec));
  }
  std::error_code ec;
  const fs::file_status status = fs::status(spec, ec);
  if (!fs::exists(status)) throw Error(fmt::format("{}: no such file or folder", spec));
  if (fs::is_directory(status)) return std::make_unique<ImageSequence>(spec, folder_files(spec));
  if (is_image_file(spec))
    return std::make_unique<ImageSequence>(spec, std::vector<fs::path>{spec});
  return std::make_unique<VideoSource>(spec);
}

}  // namespace markerservo
