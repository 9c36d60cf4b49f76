#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {

/// What `synth` renders and where it writes it.
struct FootageOptions {
  std::string scenario = "axes";
  std::string lighting = "afternoon";
  std::uint64_t seed = 1;
  double fps = 30.0;   ///< frame rate [1/s]
  int max_frames = 0;  ///< stop after this many frames; 0 for the whole scenario
  RenderOptions render;
  std::filesystem::path
      video;  ///< .avi (Motion JPEG), .mkv (lossless FFV1) or .mp4; empty for none
  std::filesystem::path images;  ///< folder for a PNG per frame; empty for none
  std::filesystem::path truth;   ///< ground-truth CSV; empty for none
  int threads = 0;               ///< render threads; 0 for all cores
};

/// What was rendered.
struct FootageSummary {
  int frames = 0;
  double seconds = 0;                 ///< wall-clock time of the whole job [s]
  double max_blur_px = 0;             ///< the largest motion blur of any frame [px]
  int frames_with_hidden_marker = 0;  ///< frames where some marker is below kVisibleFraction
};

/// Frame count of a scenario at a frame rate, capped by max_frames when it is positive.
[[nodiscard]] int footage_frames(const Scenario& scenario, double fps, int max_frames);

/// The shutter instants of frame i: one state without blur, more when the board moves
/// more than half a pixel during the exposure. Also returns the blur [px].
[[nodiscard]] std::vector<SceneState> shutter_states(const Scenario& scenario,
                                                     const CameraModel& camera,
                                                     const BoardModel& board, double time,
                                                     double exposure_time, double& blur_px);

/// Renders a scenario: writes the video, the images and the truth CSV that are asked for,
/// calling progress(done, total) as frames complete. Throws Error on bad options (an
/// unknown scenario or lighting, beginning with the name in quotes) and Failure when an
/// output cannot be written (beginning with its path).
FootageSummary render_footage(const Config& config, const FootageOptions& options,
                              const std::function<void(int, int)>& progress = {});

/// The FOURCC code for a video path by its extension; throws Error for an unknown one.
[[nodiscard]] int fourcc_for(const std::filesystem::path& path);

/// An open writer for `path` by its extension: .avi through OpenCV's own Motion JPEG encoder
/// at `jpeg_quality` [0..100], .mkv (FFV1) and .mp4 through FFmpeg, which takes no quality.
/// `fps` [1/s], `size` [px]. Throws Error beginning with the path for an unknown extension
/// ("out.gif: unknown video type ...") and Failure for a file that cannot be opened.
[[nodiscard]] cv::VideoWriter open_video_writer(const std::filesystem::path& path, double fps,
                                                cv::Size size, int jpeg_quality);

}  // namespace markerservo
