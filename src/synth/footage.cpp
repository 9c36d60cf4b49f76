#include "markerservo/synth/footage.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "markerservo/core/error.hpp"

namespace markerservo {

int footage_frames(const Scenario& scenario, double fps, int max_frames) {
  const int n = static_cast<int>(std::floor(scenario.duration() * fps)) + 1;
  return max_frames > 0 ? std::min(n, max_frames) : n;
}

std::vector<SceneState> shutter_states(const Scenario& scenario, const CameraModel& camera,
                                       const BoardModel& board, double time, double exposure_time,
                                       double& blur_px) {
  const SceneState mid = scenario.at(time);
  blur_px = 0;
  if (exposure_time <= 0) return {mid};
  const SceneState open = scenario.at(std::max(0.0, time - 0.5 * exposure_time));
  const SceneState close = scenario.at(time + 0.5 * exposure_time);
  for (const Eigen::Vector3d& p : board.marker_points()) {
    const Eigen::Vector3d a = open.T_camera_board * p;
    const Eigen::Vector3d b = close.T_camera_board * p;
    if (a.z() > 0 && b.z() > 0)
      blur_px = std::max(blur_px, (camera.project(a) - camera.project(b)).norm());
  }
  if (blur_px < 0.25) return {mid};
  // Enough instants that consecutive ones are half a pixel apart, at most 16.
  const int n = std::clamp(static_cast<int>(std::ceil(blur_px / 0.5)) + 1, 2, 16);
  std::vector<SceneState> states;
  for (int k = 0; k < n; ++k) {
    const double t = time + exposure_time * (static_cast<double>(k) / (n - 1) - 0.5);
    states.push_back(scenario.at(std::max(0.0, t)));
  }
  return states;
}

int fourcc_for(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".avi") return cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
  if (ext == ".mkv") return cv::VideoWriter::fourcc('F', 'F', 'V', '1');
  if (ext == ".mp4") return cv::VideoWriter::fourcc('m', 'p', '4', 'v');
  throw Error(
      fmt::format("{}: unknown video type \"{}\"; use .avi (Motion JPEG), "
                  ".mkv (lossless FFV1) or .mp4",
                  path.string(), ext));
}

cv::VideoWriter open_video_writer(const std::filesystem::path& path, double fps, cv::Size size,
                                  int jpeg_quality) {
  const int fourcc = fourcc_for(path);
  cv::VideoWriter writer;
  if (path.extension() == ".avi") {
    // Motion JPEG through OpenCV's own encoder: no codec library needed, deterministic.
    writer.open(path.string(), cv::CAP_OPENCV_MJPEG, fourcc, fps, size,
                {cv::VIDEOWRITER_PROP_QUALITY, jpeg_quality});
  } else {
    // FFmpeg's writer refuses the whole open for a property it does not know, and quality
    // is one of them (FFV1 is lossless anyway).
    writer.open(path.string(), cv::CAP_FFMPEG, fourcc, fps, size);
  }
  if (!writer.isOpened()) {
    throw Failure(fmt::format("{}: cannot open a video writer for this file", path.string()));
  }
  return writer;
}

FootageSummary render_footage(const Config& config, const FootageOptions& options,
                              const std::function<void(int, int)>& progress) {
  const auto start = std::chrono::steady_clock::now();
  if (!(options.fps > 0 && options.fps <= 1000)) {
    throw Error(fmt::format("fps = {}: must be a number in (0, 1000]", options.fps));
  }
  const Scenario scenario(options.scenario, options.seed);
  const Lighting lighting = lighting_preset(options.lighting);
  const SceneRenderer renderer(config.camera, config.board, lighting, options.render, options.seed);
  const int total = footage_frames(scenario, options.fps, options.max_frames);
  const cv::Size size(config.camera.width, config.camera.height);

  cv::VideoWriter writer;
  if (!options.video.empty()) {
    writer = open_video_writer(options.video, options.fps, size, 95);
  }
  if (!options.images.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.images, ec);
    if (ec) {
      throw Failure(
          fmt::format("{}: cannot create this folder ({})", options.images.string(), ec.message()));
    }
  }

  if (!options.truth.empty()) {
    // The truth is written after the last frame (into the images' folder, perhaps, created
    // above): a path that cannot take it fails before the first.
    const bool existed = std::filesystem::exists(options.truth);
    const bool writable = static_cast<bool>(std::ofstream(options.truth, std::ios::app));
    if (!existed && writable) std::filesystem::remove(options.truth);
    if (!writable) {
      throw Failure(fmt::format("{}: cannot write this file", options.truth.string()));
    }
  }

  const double exposure = lighting.exposure_time;
  std::vector<FrameTruth> truth;
  truth.reserve(static_cast<std::size_t>(total));
  const Eigen::Isometry3d armed = scenario.at(0.0).T_camera_board;
  FootageSummary summary;
  summary.frames = total;

  const int threads = options.threads > 0
                          ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int batch = 4 * threads;
  std::vector<cv::Mat> frames(static_cast<std::size_t>(batch));
  for (int first = 0; first < total; first += batch) {
    const int count = std::min(batch, total - first);
    std::vector<std::vector<SceneState>> shutters(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
      const int i = first + k;
      const double t = i / options.fps;
      double blur = 0;
      shutters[static_cast<std::size_t>(k)] =
          shutter_states(scenario, config.camera, config.board, t, exposure, blur);
      truth.push_back(
          compute_truth(config.camera, config.board, scenario.at(t), armed, i, t, blur));
      summary.max_blur_px = std::max(summary.max_blur_px, blur);
    }
    // Frames are independent (each has its own noise seed), so they render in parallel and
    // the result does not depend on the number of threads.
    cv::parallel_for_(
        cv::Range(0, count),
        [&](const cv::Range& r) {
          for (int k = r.start; k < r.end; ++k) {
            frames[static_cast<std::size_t>(k)] = renderer.render(
                shutters[static_cast<std::size_t>(k)], static_cast<std::uint64_t>(first + k));
          }
        },
        threads);
    for (int k = 0; k < count; ++k) {
      const cv::Mat& f = frames[static_cast<std::size_t>(k)];
      if (writer.isOpened()) writer.write(f);
      if (!options.images.empty()) {
        const auto file = options.images / fmt::format("frame_{:06d}.png", first + k);
        if (!cv::imwrite(file.string(), f)) {
          throw Failure(fmt::format("{}: cannot write {}", options.images.string(), file.string()));
        }
      }
    }
    if (progress) progress(first + count, total);
  }
  for (const FrameTruth& f : truth) {
    const bool hidden = std::any_of(f.markers.begin(), f.markers.end(), [](const MarkerTruth& m) {
      return m.visibility < kVisibleFraction;
    });
    summary.frames_with_hidden_marker += hidden ? 1 : 0;
  }
  if (!options.truth.empty()) write_truth_csv(options.truth, truth);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace markerservo
