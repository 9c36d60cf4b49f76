#pragma once

#include <chrono>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "markerservo/source/camera_controls.hpp"
#include "markerservo/source/frame_truth.hpp"
#include "markerservo/source/stream_options.hpp"

namespace markerservo {

/// A sequence of frames, the first stage of the pipeline. Every frame it returns is BGR
/// 8-bit (CV_8UC3); a frame that decodes to something else is converted (grey, BGRA,
/// 16-bit, float) or, when it cannot be, skipped and counted in skipped().
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  /// The next frame, or nullopt at the end of the sequence.
  [[nodiscard]] virtual std::optional<cv::Mat> next() = 0;

  /// Frame rate [1/s]; 30 (the thesis's camera) when the source does not say.
  [[nodiscard]] virtual double fps() const = 0;

  /// Size of the first frame [px].
  [[nodiscard]] virtual cv::Size size() const = 0;

  /// What the source reads, for messages: "video axes.avi", "synth axes, evening, seed 1".
  [[nodiscard]] virtual std::string description() const = 0;

  /// Number of frames when known before reading them (a video's count is the container's
  /// estimate), else nullopt.
  [[nodiscard]] virtual std::optional<int> frame_count() const = 0;

  /// When the frame last returned by next() was captured, on the steady clock (the clock of
  /// ControlLoop); precondition: next() has returned a frame. The safety layer's watchdog
  /// judges a frame's age as now minus this, so a source that hands out old frames (a camera
  /// that buffers, a pipeline that falls behind) is halted, not only one that stops:
  ///  - a V4L2 camera: the driver's buffer timestamp (see steady_time_from_v4l2_ms), or the
  ///    time the frame was read where the driver gives none on the monotonic clock;
  ///  - a network stream or a GStreamer pipeline: the time the frame arrived;
  ///  - a recorded video, an image sequence and synth: the time the frame is due when played
  ///    at fps() from the first next() on, start + index / fps, or the time it is handed out
  ///    when that is earlier (a reader faster than real time sees fresh frames).
  [[nodiscard]] virtual std::chrono::steady_clock::time_point capture_time() const = 0;

  /// Ground truth of the frame last returned by next(), for synthetic sources; else nullopt.
  [[nodiscard]] virtual std::optional<FrameTruth> truth() const { return std::nullopt; }

  /// True for a camera or a stream: frames come as they are captured; a camera's sequence
  /// ends when it stops delivering them (unplugged), a stream's when it is interrupted.
  [[nodiscard]] virtual bool live() const { return false; }

  /// Asks a next() that waits for frames (a network stream during an outage) to return
  /// nullopt, the end of the sequence, and every later next() to do the same; callable from
  /// any thread. Sources whose next() never waits long ignore it.
  virtual void interrupt() {}

  /// Frames that decoded to an image that could not be converted to BGR 8-bit, or not at all.
  [[nodiscard]] int skipped() const { return skipped_; }

 protected:
  void count_skipped() { ++skipped_; }

 private:
  int skipped_ = 0;
};

/// A V4L2 buffer timestamp as OpenCV's V4L2 backend reports it in CAP_PROP_POS_MSEC [ms]
/// (v4l2_buffer.timestamp, 1000 tv_sec + tv_usec / 1000), as a steady-clock time. Drivers
/// stamp buffers with CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC; uvcvideo at the
/// start of the frame's transfer), which is std::chrono::steady_clock on Linux, so the value
/// maps onto it without an offset. Nullopt when it cannot be such a time: not finite, <= 0
/// (no frame read yet) or after `now` (another clock, e.g. a driver on CLOCK_REALTIME).
[[nodiscard]] std::optional<std::chrono::steady_clock::time_point> steady_time_from_v4l2_ms(
    double pos_msec, std::chrono::steady_clock::time_point now);

/// What a camera is asked for; 0 (or an unset control) leaves the driver's default.
struct CaptureOptions {
  int width = 0;              ///< frame width [px]
  int height = 0;             ///< frame height [px]
  double fps = 0;             ///< frame rate [1/s]
  CameraControls controls{};  ///< exposure, gain, white balance, focus (`camera.*` keys)
  StreamOptions stream{};     ///< timeouts and reconnection of a network stream or pipeline
};

/// True when `spec` names a camera: a device index of up to three digits ("0") or a device
/// node ("/dev/video0").
[[nodiscard]] bool is_camera_spec(const std::string& spec);

/// Opens the frames named by `spec`:
///  - a camera, "0" or "/dev/video0", through OpenCV's V4L2 backend with `capture`'s size,
///    rate and controls (what the driver accepted is in its description()); a read that
///    fails (the camera unplugged) ends the sequence;
///  - a network stream, `rtsp://`, `rtsps://`, `http://`, `https://`, or a GStreamer
///    pipeline, `gst:PIPELINE`, read and reconnected with `capture.stream` as
///    open_stream_source (markerservo/source/stream_source.hpp) says;
///  - a video file (anything OpenCV's VideoCapture reads: .avi, .mkv, .mp4 ...);
///  - a folder of images (.png, .jpg, .jpeg, .bmp, .tif, .tiff, .ppm, .pgm, .webp), read in
///    the order of their names;
///  - a printf pattern such as `frames/frame_%06d.png`, counting from 0 (or from 1 when there
///    is no frame 0) until the first missing number.
/// Throws Error (usage) beginning with the spec ("clip.avi: no such file or folder") when it
/// names nothing that can be read: a missing file, a file that is not a video, an empty
/// folder, a `synth:` spec (synthetic footage is the simulation layer's: open_input of
/// markerservo/synth/synth_source.hpp opens it and everything here); Failure when a camera
/// or a stream cannot be opened or delivers no frame.
[[nodiscard]] std::unique_ptr<FrameSource> open_source(const std::string& spec,
                                                       const CaptureOptions& capture = {});

/// Capture times of a recorded source played at its frame rate: frame i is due at
/// start + i / fps, the start being the first hand-out. A frame handed out after it is due
/// is as old as a camera's frame would be by then; one handed out earlier is fresh.
class PlaybackClock {
 public:
  /// The capture time of frame `index` handed out now, at `fps` frames per second [1/s].
  [[nodiscard]] std::chrono::steady_clock::time_point capture_time(int index, double fps);

 private:
  std::optional<std::chrono::steady_clock::time_point> start_;
};

/// `image` as BGR 8-bit: grey and BGRA are converted, 16-bit unsigned scaled by 1/257,
/// float scaled from [0, 1]. Nullopt for an empty image, for 2 or more than 4 channels and
/// for signed integer or half-float depths.
[[nodiscard]] std::optional<cv::Mat> to_bgr8(const cv::Mat& image);

}  // namespace markerservo
