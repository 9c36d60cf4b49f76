#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/core/board.hpp"
#include "markerservo/eval/detection_eval.hpp"
#include "markerservo/eval/twist_eval.hpp"

namespace markerservo {

/// Whether this build can render and detect a board kind, as the comparison needs: one entry
/// per BoardKind. A kind that is configured but not yet rendered and detected is an Error
/// when named; a new kind enters here with `false` until synth draws it and a detector finds it.
struct ComparableKind {
  BoardKind kind;
  bool built;
};
inline constexpr std::array<ComparableKind, 3> kComparableKinds{{
    {BoardKind::colour, true},
    {BoardKind::aruco, true},
    {BoardKind::apriltag, true},
}};

/// The names of the kinds kComparableKinds has built, "colour, aruco", for messages and help.
[[nodiscard]] std::string comparable_kind_names();

/// The board kinds named in `list`, comma-separated ("colour,aruco"), in its order. Throws
/// Error, its message beginning with `list`, for an empty name, an unknown name, a kind this
/// build cannot render and detect yet (kComparableKinds) or a kind named twice.
[[nodiscard]] std::vector<BoardKind> parse_board_kinds(const std::string& list);

/// The board `configured` with the markers of `kind` at the same places: the same plate
/// (size and colour), marker positions and outer_size (a tag's side, border included, is the
/// colour marker's outer square). A colour board, or a board of the other tag kind, becomes
/// tags of the default codes (aruco: dictionary 4x4_50; apriltag: family tag36h11) with ids
/// 0..3 for A..D; a tag board becomes the default colour board's
/// markers (its colours, and its inner square at the same share of outer_size). `configured`
/// itself when it already is of `kind`. The result passes the configuration's board checks.
[[nodiscard]] BoardModel board_of_kind(const BoardModel& configured, BoardKind kind);

/// The twist figures of one phase of a run, from the configured law's evaluation.
struct PhaseTwist {
  std::string phase;
  int frames = 0;              ///< frames of the phase after arming [-]
  Creep creep;                 ///< commands while the board was still in this phase
  Feel feel;                   ///< jitter and lag over this phase's frames
  TwistRegression regression;  ///< the twist check over this phase's frames
};

/// Detection time per frame [ms], both detectors on the same frames.
struct DetectTimes {
  std::vector<double> tracking_ms;    ///< the detector with search windows, per frame
  std::vector<double> full_frame_ms;  ///< the detector searching every frame whole
};

/// One board kind on the comparison's footage.
struct KindComparison {
  BoardKind kind = BoardKind::colour;
  BoardModel board;                         ///< the board rendered and detected
  std::string source;                       ///< the footage's description
  DetectionReport detection;                ///< of the tracking detector's detections
  TwistEval twist;                          ///< the configured law on them
  std::vector<PhaseTwist> phases;           ///< in the order of detection.phases
  DetectTimes times;                        ///< per frame
  std::vector<std::string> phase_of_frame;  ///< the truth's phase per frame
};

/// What the comparison runs on.
struct ComparisonOptions {
  std::string input;              ///< synth:SCENARIO[:LIGHTING[:SEED]], rendered anew for each kind
  int max_frames = 0;             ///< the first frames only when positive
  std::string detector = "fast";  ///< DetectorOptions::kind
  EvalOptions eval;
};

/// Called after each frame of a kind with the kind's index, the frame's index and the
/// footage's frame count (when known).
using ComparisonProgress = std::function<void(std::size_t, int, std::optional<int>)>;

/// Renders options.input with each kind's board (board_of_kind of config.board), runs the
/// tracking and the full-frame detector on every frame (timing both on one OpenCV thread,
/// alternating which goes first) and evaluates the tracking one's detections and the configured
/// law's twist, overall and per phase. Throws Error when the input is not a synth: spec or an
/// option is bad.
[[nodiscard]] std::vector<KindComparison> compare_board_kinds(
    const Config& config, const std::vector<BoardKind>& kinds, const ComparisonOptions& options,
    const ComparisonProgress& progress = {});

/// Median of `values` [their unit]; NaN when empty.
[[nodiscard]] double median_of(std::vector<double> values);

/// The figures of one kind over all frames (phase empty) or one phase, for tables and JSON.
struct ComparisonRow {
  std::string phase;  ///< empty: all frames
  FrameCounts counts;
  ErrorStats error;  ///< centre error [px]
  int twist_frames = 0;
  Creep creep;
  Feel feel;
  TwistRegression regression;
  double tracking_ms = 0;    ///< median [ms]
  double full_frame_ms = 0;  ///< median [ms]
};

/// The rows of one kind: all frames first, then each phase.
[[nodiscard]] std::vector<ComparisonRow> comparison_rows(const KindComparison& k);

/// Markdown: one row per phase (all frames first) and kind, with the detection rate, wrong
/// frames, centre error (RMS, p95), creep, jitter, worst lag, the twist check and the median
/// detection times.
[[nodiscard]] std::string comparison_table(const std::vector<KindComparison>& kinds);

/// Every kind and figure as JSON: `kinds` (per kind its board, `all` and `phases`).
[[nodiscard]] nlohmann::json comparison_to_json(const std::vector<KindComparison>& kinds);

/// Writes `dir/report.md` (the table) and per phase `dir/compare_<n>_<phase>.png`: grouped
/// bars per kind of the detection rate, the centre error and the detection times. Creates
/// `dir`; throws Error when a file cannot be written. Returns the files written, report first.
std::vector<std::filesystem::path> write_comparison_report(const std::vector<KindComparison>& kinds,
                                                           const std::filesystem::path& dir,
                                                           const std::string& title);

}  // namespace markerservo
