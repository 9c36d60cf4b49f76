#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/markers/detection.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {

/// The twist check: how each commanded axis follows the six true displacement axes.
struct TwistRegression {
  /// Standardised regression coefficients: row i regresses commanded axis i on the six true
  /// axes (columns), each variable scaled to unit standard deviation. A perfect controller
  /// has the identity. Zero where an axis did not vary.
  Eigen::Matrix<double, 6, 6> beta = Eigen::Matrix<double, 6, 6>::Zero();
  Vector6d r_squared = Vector6d::Zero();  ///< per commanded axis [0..1]
  Vector6d range = Vector6d::Zero();      ///< largest minus smallest of each true axis [m, rad]
  std::array<bool, 6> moved{};            ///< true axis varied (standard deviation above zero)
  /// True axis moved enough, over enough frames, for its figures to mean something: only
  /// these enter the fit, and only their rows are reported (TwistRegressionOptions).
  std::array<bool, 6> measurable{};
  /// The other true axis this one moved together with most alike, when it moved too much
  /// with the others (TwistRegressionOptions::max_inflation), -1 for none: the fit cannot
  /// tell them apart.
  std::array<int, 6> moved_with{-1, -1, -1, -1, -1, -1};
  Vector6d correlation = Vector6d::Zero();  ///< with moved_with [-1, 1]
  int samples = 0;                          ///< frames with a valid command

  /// Largest |beta(i, j)| with i != j over the measurable true axes j and the commanded axes
  /// i whose true axis did not move with them: how much the motion that was measured leaks
  /// into the other commanded axes.
  [[nodiscard]] double max_leak() const;

  /// True when some axis is measurable.
  [[nodiscard]] bool any_measurable() const;

  /// Largest |beta(i, j)| with j != i over the row of commanded axis i.
  [[nodiscard]] double max_cross(int i) const;
};

/// The least a true axis must move, and the fewest frames, for the regression to say how
/// the command follows it: below them the figures are noise and are not computed.
struct TwistRegressionOptions {
  int min_samples = 30;             ///< frames with a valid command [-]
  double min_linear_range = 0.02;   ///< max - min of a translation axis [m], twice the dead zone
  double min_angular_range = 0.07;  ///< max - min of a rotation axis [rad] (4 degrees)
  /// Most an axis's variance may be inflated by the others it moved with (1 / (1 - R^2) of it
  /// on them; 10 is the usual limit) [-].
  double max_inflation = 10.0;
};

/// Regresses commanded[k] (six axes) on truth[k] (six axes) over the k given, on the true
/// axes that are measurable (see TwistRegressionOptions). Throws Error when the two differ
/// in length.
[[nodiscard]] TwistRegression regress_twist(const std::vector<Vector6d>& commanded,
                                            const std::vector<Vector6d>& truth,
                                            const TwistRegressionOptions& options = {});

/// Why no figure is computed for axis `i` ("12 frames with a command, at least 30 needed",
/// "x moved 4.1 mm, at least 20 mm needed", "x moved together with rz (correlation -0.99)");
/// empty when it is measurable.
[[nodiscard]] std::string not_measurable_reason(const TwistRegression& r, int i,
                                                const TwistRegressionOptions& options = {});

/// When the board counts as held still at its armed pose, for the creep figures: its true
/// displacement from the armed pose stays within the tolerances (the hand's tremor and sway,
/// below the dead zones) in this frame and in `window` frames either side, so a frame where a
/// move passes through the armed pose does not count.
struct StillOptions {
  double linear = 0.005;    ///< largest |dx|, |dy|, |dz| [m]
  double angular = 0.0175;  ///< largest |rx|, |ry|, |rz| [rad] (1 degree)
  int window = 5;           ///< frames either side that must be still too [-]
};

/// Per frame, whether the board is held still at its armed pose (StillOptions), from the
/// true displacements of consecutive frames.
[[nodiscard]] std::vector<bool> still_frames(const std::vector<Vector6d>& truth,
                                             const StillOptions& options = {});

/// Creep: what the controller commands while the board is held still at its armed pose.
struct Creep {
  int still = 0;                        ///< still frames after arming [-]
  int commanding = 0;                   ///< of those, frames in which some axis commands motion [-]
  Vector6d largest = Vector6d::Zero();  ///< largest |twist| per axis over them [m/s, rad/s]
  /// Share of still frames with a command [0..1]; 0 when there is none.
  [[nodiscard]] double share() const { return still > 0 ? double(commanding) / still : 0.0; }
};

/// What counts as slow motion, an onset and a delay for the feel figures.
struct FeelOptions {
  double slow_linear = 0.05;   ///< largest true speed of a translation axis counted as slow [m/s]
  double slow_angular = 0.17;  ///< of a rotation axis [rad/s] (about 10 degrees/s)
  int max_lag = 10;            ///< largest delay the cross-correlation tries, either way [frames]
  int rest_frames = 5;         ///< frames an axis must have been silent before an onset [-]
};

/// What the operator feels, per axis x, y, z, rx, ry, rz, beside the creep.
struct Feel {
  /// RMS of the command's frame-to-frame change beyond gain x the true displacement's change,
  /// over frames where the axis commands in this frame and the one before while its true
  /// speed is slow (FeelOptions) [m/s, rad/s]; NaN without such frames.
  Vector6d jitter = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::array<int, 6> jitter_frames{};  ///< frames the jitter is over [-]
  /// Delay of the command behind the true displacement less its dead zone: the shift that
  /// maximises their cross-correlation, refined between frames by a parabola through the peak
  /// [frames]; NaN where the axis did not move enough (TwistRegressionOptions ranges).
  Vector6d lag_frames = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  double frame_ms = std::numeric_limits<double>::quiet_NaN();  ///< median frame period [ms]
  /// Median |true displacement| at the frames where the axis's command started, after
  /// FeelOptions::rest_frames silent frames, and lasted as many, in the direction the board
  /// kept moving away along it while every other axis stayed within StillOptions [m, rad];
  /// NaN without onsets.
  Vector6d threshold = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::array<int, 6> onsets{};  ///< onsets the threshold is the median of [-]

  /// lag_frames in milliseconds [ms].
  [[nodiscard]] Vector6d lag_ms() const { return lag_frames * frame_ms; }
};

/// The feel figures of a run: `twist` commanded per frame (NaN when invalid), `truth` the
/// true displacement from the armed pose, `time` per frame [s], `gain` per axis (gain x
/// sensitivity) [1/s], `zone` the fixed dead zone per axis [m, rad] (the lag is of the
/// command behind the true displacement less its zone, which a delay-free command follows).
/// Throws Error when the three differ in length.
[[nodiscard]] Feel measure_feel(const std::vector<Vector6d>& twist,
                                const std::vector<Vector6d>& truth, const std::vector<double>& time,
                                const Vector6d& gain, const Vector6d& zone,
                                const FeelOptions& options = {});

/// A control law run over footage with truth.
struct TwistEval {
  std::string label;    ///< e.g. "least_squares (default)"
  ServoSettings servo;  ///< the law, interaction, depth, gains and dead zones used
  int arm_frame = -1;  ///< first frame with all four markers found, where arming began; -1 for none
  int frames = 0;      ///< frames from the one that completed arming on
  int valid = 0;       ///< of those, frames with a command
  std::vector<double> time;        ///< per frame from the arm frame on [s]
  std::vector<Vector6d> twist;     ///< commanded controller twist per frame; NaN when invalid
  std::vector<Vector6d> truth;     ///< true displacement from the armed pose (the mean true pose
                                   ///< over the arming window) [m, rad]
  std::vector<std::string> phase;  ///< the scenario phase per frame, as `time`
  TwistRegression regression;
  Creep creep;  ///< commands while the board was held still
  Feel feel;    ///< jitter, lag and threshold
};

/// The own-coefficient, cross and R-squared summary over the measurable axes, e.g. "own
/// coefficient >= 0.951, cross <= 0.102, R-squared >= 0.903 over x, rz", or why it cannot be
/// computed ("cannot be computed: no axis moved enough (x moved 4.1 mm, at least 20 mm needed;
/// ...)").
[[nodiscard]] std::string twist_summary(const TwistRegression& r);

/// Runs the law of `servo` on the detections (arming at the first frame with all four
/// markers found, as `markerservo run` does) and regresses its commanded twist on the true
/// displacement from the arm frame's pose; counts its creep on the still frames. Throws Error
/// when the two differ in length.
[[nodiscard]] TwistEval evaluate_twist(const std::vector<Detection>& detections,
                                       const std::vector<FrameTruth>& truth, const Config& config,
                                       const ServoSettings& servo, const std::string& label);

/// The thesis's law for comparison: four triangles, L at the desired pose, a constant depth
/// (servo.constant_depth), gains and dead zones as configured.
[[nodiscard]] ServoSettings thesis_servo(const ServoSettings& configured);

/// Every law on the same detections: the configured one first (labelled "(configured)"),
/// then the other three, then the thesis's.
[[nodiscard]] std::vector<TwistEval> evaluate_laws(const std::vector<Detection>& detections,
                                                   const std::vector<FrameTruth>& truth,
                                                   const Config& config);

/// Appends a "Twist check" section (twist_tables and the plot of the first evaluation,
/// written as `dir/twist_timeline.png`) to `dir/report.md`. Throws Error when a file cannot
/// be written.
void append_twist_report(const std::vector<TwistEval>& evals, const std::filesystem::path& dir);

/// Markdown: per law a line of own coefficients, worst cross coefficients and R-squared,
/// then the 6x6 table of the first evaluation.
[[nodiscard]] std::string twist_tables(const std::vector<TwistEval>& evals);

/// Markdown: per law the creep and, per axis, the jitter, the lag and the threshold.
[[nodiscard]] std::string feel_tables(const std::vector<TwistEval>& evals);

/// Draws, for each axis's `ramp-AXIS` phase of `eval` (the `ramp` scenario), the command
/// against the true displacement on the way out, with gain x displacement for reference:
/// translations above, rotations below, into `png`. Returns false, writing nothing, when
/// `eval` has no such phase; throws Error when the file cannot be written.
bool write_feel_threshold_plot(const TwistEval& eval, const std::filesystem::path& png);

/// Draws each axis's commanded twist beside its true displacement (scaled by the gain) over
/// time into `png`, for the first evaluation.
void write_twist_plot(const TwistEval& eval, const std::filesystem::path& png);

/// The evaluations as JSON: per law the 6x6 beta (rows commanded axes), R-squared, samples.
[[nodiscard]] nlohmann::json twist_to_json(const std::vector<TwistEval>& evals);

}  // namespace markerservo
