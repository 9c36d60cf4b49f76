// `markerservo detect`: runs the detector on every frame and writes what it found.
#include <fmt/format.h>

#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>

#include "commands.hpp"
#include "common.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/detection_csv.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/view/overlay.hpp"

namespace markerservo::cli {
namespace {

struct DetectArgs {
  DetectorArgs detector;
  std::string csv = "detections.csv";
  std::string annotated;
};

int run_detect(const DetectArgs& a) {
  if (!a.annotated.empty()) {
    // A bad extension fails before the run, not after it.
    for_flag("--annotated", a.annotated, [&] { static_cast<void>(fourcc_for(a.annotated)); });
  }
  DetectionSetup setup = open_detection(a.detector, "detect");
  std::optional<DetectionCsvWriter> csv;
  if (!a.csv.empty()) for_flag("--csv", a.csv, [&] { csv.emplace(a.csv); });
  // The annotated video opens with the first frame, when its size is known.
  std::optional<cv::VideoWriter> video;
  const double fps = setup.source->fps();
  cv::Size video_size;
  const auto on_frame = [&](int i, const cv::Mat& frame, const Detection& d) {
    if (csv) for_flag("--csv", a.csv, [&] { csv->write(i, d); });
    if (a.annotated.empty()) return;
    if (!video) {
      video_size = frame.size();
      video = for_flag("--annotated", a.annotated,
                       [&] { return open_video_writer(a.annotated, fps, video_size, 90); });
    }
    cv::Mat out = frame.clone();
    draw_detection(out, d);
    // Image folders may change size; a video cannot.
    if (out.size() != video_size) cv::resize(out, out, video_size);
    video->write(out);
  };
  const DetectionRun r = run_with_progress(setup, a.detector, "detect", on_frame);
  fmt::print(
      "detect: {} frames, all four markers found in {} ({:.1f} %), {:.3f} ms per frame "
      "on average ({} detector{})\n",
      r.detections.size(), r.frames_all_found(),
      r.detections.empty()
          ? 0.0
          : 100.0 * r.frames_all_found() / static_cast<double>(r.detections.size()),
      r.mean_ms(), a.detector.detector, a.detector.no_tracking ? ", no tracking" : "");
  if (csv) fmt::print("detect: csv       {}\n", a.csv);
  if (video) fmt::print("detect: annotated {}\n", a.annotated);
  return 0;
}

}  // namespace

Action add_detect(CLI::App& app) {
  auto args = std::make_shared<DetectArgs>();
  CLI::App* sub = app.add_subcommand(
      "detect",
      "Find the board's markers A..D in every frame and write a CSV: frame,marker,found,u,v,"
      "status,size_px (u, v in pixels; empty when missing).");
  add_detector_options(sub, args->detector, true);
  sub->add_option("--csv", args->csv, "detections CSV; \"\" for none")->capture_default_str();
  sub->add_option("--annotated", args->annotated,
                  "also write a video (.avi, .mkv, .mp4) with found markers as green squares, "
                  "predicted ones yellow");
  return [args] { return run_detect(*args); };
}

}  // namespace markerservo::cli
