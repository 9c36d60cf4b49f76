#pragma once

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "markerservo/markers/detection.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {

/// Thresholds of the evaluation.
struct EvalOptions {
  double accurate_px = 1.5;  ///< a found marker within this of its truth is accurate [px]
  double wrong_px = 10.0;    ///< a found marker further than this from its truth, or further
                             ///< than half the distance to the nearest other marker's truth
                             ///< when that is smaller, is a wrong detection [px]
  double visible_fraction = kVisibleFraction;  ///< a marker with this much of its inner square
                                               ///< in view must be found [0..1]
};

/// How one marker fared in one frame.
enum class MarkerOutcome : std::uint8_t {
  hidden,      ///< not visible enough to be required, and not found
  accurate,    ///< found within accurate_px of its truth
  inaccurate,  ///< found, further than accurate_px but not a wrong detection
  missed,      ///< visible but not found (predicted counts as not found)
  wrong,       ///< found too far from its truth, or found when its truth is not visible at all
};

/// One marker in one frame.
struct MarkerFrameEval {
  MarkerOutcome outcome = MarkerOutcome::hidden;
  MarkerStatus status = MarkerStatus::missing;  ///< what the detector reported
  bool visible = false;                         ///< visibility >= visible_fraction
  double error_px = 0;  ///< distance of the found centre to the truth [px]; NaN unless found
};

/// One frame of the timeline.
struct FrameEval {
  int frame = 0;                           ///< the truth's frame index
  std::string phase;                       ///< the truth's scenario phase
  std::array<MarkerFrameEval, 4> markers;  ///< A..D
  int visible = 0;                         ///< markers required to be found
  int missed = 0;                          ///< visible markers not found
  bool wrong = false;                      ///< some marker is a wrong detection
  bool detected = false;                   ///< every visible marker found within accurate_px
};

/// Distribution of centre errors [px].
struct ErrorStats {
  int count = 0;      ///< errors in the sample
  double rms = 0;     ///< root mean square [px]
  double median = 0;  ///< [px]
  double p95 = 0;     ///< 95th percentile, interpolated between ranks [px]
  double max = 0;     ///< [px]
};

/// The thesis's figures (chapter 5.4.1) over a set of frames.
struct FrameCounts {
  int frames = 0;
  int one_missed = 0;          ///< frames with exactly one visible marker not found
  int two_or_more_missed = 0;  ///< frames with two or more visible markers not found
  int wrong = 0;               ///< frames with at least one wrong detection
  int with_error = 0;          ///< frames with a missed marker or a wrong detection
  int detected = 0;            ///< frames with every visible marker found within accurate_px

  /// detected / frames [0..1]; 1 for no frames.
  [[nodiscard]] double detection_rate() const;
  /// (frames - with_error) / frames, the thesis's "detected correctly" [0..1]; 1 for no frames.
  [[nodiscard]] double error_free_rate() const;
};

/// One marker over all frames.
struct MarkerSummary {
  int visible = 0;     ///< frames where it was visible
  int found = 0;       ///< frames where it was reported found
  int predicted = 0;   ///< frames where it was reported predicted
  int accurate = 0;    ///< frames with outcome accurate
  int inaccurate = 0;  ///< frames with outcome inaccurate
  int missed = 0;      ///< frames with outcome missed
  int wrong = 0;       ///< frames with outcome wrong
  ErrorStats error;    ///< over its found visible frames that are not wrong [px]
};

/// One phase of the scenario (the truth's `phase` column), in order of first appearance.
struct PhaseSummary {
  std::string phase;
  FrameCounts counts;
  ErrorStats error;  ///< over the phase's found visible markers that are not wrong [px]
};

/// The evaluation of a detector on footage with ground truth.
struct DetectionReport {
  EvalOptions options;
  FrameCounts counts;
  ErrorStats error;  ///< over every found visible marker that is not a wrong detection [px]
  std::array<MarkerSummary, 4> markers;  ///< A..D
  std::vector<PhaseSummary> phases;
  std::vector<FrameEval> frames;  ///< the timeline, one entry per frame
};

/// Compares detections[i] with truth[i] for every frame. Centre errors are collected over
/// found markers that are visible and not wrong detections; a wrong detection is counted
/// apart so that an identity swap cannot hide in an RMS. Throws Error when the two differ in
/// length or an option is out of range.
[[nodiscard]] DetectionReport evaluate_detections(const std::vector<Detection>& detections,
                                                  const std::vector<FrameTruth>& truth,
                                                  const EvalOptions& options = {});

/// The thesis's results (chapter 5.4.1), for comparison: frames, one missed, two or more
/// missed, wrong, for the morning, afternoon and evening videos.
struct ThesisResult {
  const char* video;
  int frames;
  int one_missed;
  int two_or_more_missed;
  int wrong;
};
inline constexpr std::array<ThesisResult, 3> kThesisResults{{
    {"morning", 616, 25, 35, 0},
    {"afternoon", 574, 17, 20, 0},
    {"evening", 750, 22, 23, 3},
}};

/// The summary as a Markdown table: this run beside the thesis's three videos.
[[nodiscard]] std::string summary_table(const DetectionReport& report);

/// Size of each plot write_detection_report draws [px].
inline constexpr int kReportPlotWidth = 1200;
inline constexpr int kTimelinePlotHeight = 460;
inline constexpr int kStripPlotHeight = 250;

/// Writes `dir/report.md` (summary beside the thesis, per-marker and per-phase tables) and
/// its plots `dir/error_timeline.png` (centre error per marker and frame, log scale, missed
/// and wrong frames marked) and `dir/found_strip.png` (each marker's outcome per frame).
/// Creates `dir`; throws Error when a file cannot be written. Returns the files written.
std::vector<std::filesystem::path> write_detection_report(const DetectionReport& report,
                                                          const std::filesystem::path& dir,
                                                          const std::string& title);

/// The report as JSON: options, counts and rates, error statistics, per marker (keyed A..D),
/// per phase, and the timeline (per frame: missed, wrong, detected, error_px per marker or
/// null).
[[nodiscard]] nlohmann::json report_to_json(const DetectionReport& report);

}  // namespace markerservo
