#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/core/enum_names.hpp"
#include "markerservo/servo/control_law.hpp"

namespace markerservo {

/// What carries the closed loop's camera.
enum class ClosedLoopCamera {
  arm,   ///< the simulated RV-6S's flange (eye-in-hand), driven through the chain of
         ///< `run --sink sim`: axis map, safety layer, resolved-rate control with its limits
  free,  ///< nothing: the camera moves by the controller twist itself, without limits (the
         ///< control law alone)
};

/// `eval --closed-loop-camera`'s names.
constexpr std::array<EnumName<ClosedLoopCamera>, 2> enum_names(ClosedLoopCamera) {
  return {{{ClosedLoopCamera::arm, "arm"}, {ClosedLoopCamera::free, "free"}}};
}
static_assert(enum_names_valid<ClosedLoopCamera>());

/// The simulated arm's tool centre point (TCP), the point its twist moves and turns about.
enum class ClosedLoopTcp {
  board,   ///< on the optical axis at the armed board distance: the board centre of the armed
           ///< view, the point the controller twist is about
  flange,  ///< the flange, as `run --sink sim` (no tool)
};

/// `eval --closed-loop-tcp`'s names.
constexpr std::array<EnumName<ClosedLoopTcp>, 2> enum_names(ClosedLoopTcp) {
  return {{{ClosedLoopTcp::board, "board"}, {ClosedLoopTcp::flange, "flange"}}};
}
static_assert(enum_names_valid<ClosedLoopTcp>());

/// How a closed-loop trial ended.
enum class TrialOutcome {
  converged,    ///< the RMS feature error fell below converged_px
  lost,         ///< the law gave no command: fewer than three markers in view, or no solve
  joint_limit,  ///< a joint at its position limit held the arm still for stall_frames frames
  singular,     ///< out of steps with the arm damped near a singularity in the last frame
  timeout,      ///< out of steps otherwise
};

/// The outcomes' names, as `eval --closed-loop` prints them.
constexpr std::array<EnumName<TrialOutcome>, 5> enum_names(TrialOutcome) {
  return {{{TrialOutcome::converged, "converged"},
           {TrialOutcome::lost, "lost"},
           {TrialOutcome::joint_limit, "joint_limit"},
           {TrialOutcome::singular, "singular"},
           {TrialOutcome::timeout, "timeout"}}};
}
static_assert(enum_names_valid<TrialOutcome>());

/// Number of TrialOutcome values.
inline constexpr int kTrialOutcomes = 5;

/// Lower-case name of an outcome, e.g. "joint_limit".
[[nodiscard]] std::string_view to_string(TrialOutcome outcome);

/// "arm" or "free".
[[nodiscard]] std::string_view to_string(ClosedLoopCamera camera);

/// "board" or "flange".
[[nodiscard]] std::string_view to_string(ClosedLoopTcp tcp);

/// The closed loop's default camera mount: looking along the tool axis (flange z), its
/// optical centre 0.06 m in front of the flange, turned +90 deg about the axis so that at the
/// armed pose of ClosedLoopOptions its x is the robot's right (base -y) and its y points down.
[[nodiscard]] Eigen::Isometry3d closed_loop_T_flange_camera();

/// The closed-loop check of the control law: a camera looking at a board fixed in the world,
/// from random offsets back to the armed view.
struct ClosedLoopOptions {
  int trials = 1000;
  std::uint64_t seed = 42;
  double max_offset_m = 0.10;   ///< start offsets drawn uniformly in a ball of this radius [m]
  double max_angle_deg = 25.0;  ///< start rotations up to this angle, uniform axis [deg]
  double period_s = 0.04;       ///< control period (25 frames per second) [s]
  double gain = 5.0;            ///< loop gain lambda: twist = lambda * displacement [1/s]
  int max_steps = 500;          ///< steps before a trial counts as not converged
  double converged_px = 0.1;    ///< RMS feature error that ends a trial as converged [px]
  double noise_px = 0.0;        ///< Gaussian noise on every centre, standard deviation [px]

  ClosedLoopCamera camera = ClosedLoopCamera::arm;  ///< what carries the camera
  ClosedLoopTcp tcp = ClosedLoopTcp::board;         ///< the arm's TCP (arm camera only)
  /// The arm's joints at the armed view, J1..J6 [deg]: upper arm 25 deg forward, forearm 70
  /// deg down, wrist 70 deg up, the tool axis horizontal along base x, the flange at
  /// (0.490, 0, 0.342) m; J5 in the middle of its range on this side of the wrist singularity
  /// (docs/control-laws.md, "Closed loop").
  std::array<double, 6> armed_deg{0, 25, 45, 0, -70, 0};
  /// The camera on the flange (eye-in-hand) [m].
  Eigen::Isometry3d T_flange_camera = closed_loop_T_flange_camera();
  /// The axis map: false (default) the camera mount's, axes_from_rotation(R_base_camera) at
  /// the armed pose; true the config's axes.map as it is.
  bool config_axes = false;
  int max_draws = 100;   ///< start draws per trial before an unreachable region is an Error
  int stall_frames = 5;  ///< frames in a row with the arm held by a joint limit that end a trial
};

/// One trial.
struct ClosedLoopTrial {
  TrialOutcome outcome = TrialOutcome::timeout;
  bool converged = false;                ///< outcome == converged
  int steps = 0;                         ///< steps taken
  double start_error_px = 0;             ///< RMS feature error at the start [px]
  double final_error_px = 0;             ///< RMS feature error at the end [px]
  double start_offset_m = 0;             ///< |translation| of the start offset [m]
  double start_angle_deg = 0;            ///< rotation angle of the start offset [deg]
  LawStatus law_status = LawStatus::ok;  ///< the law's status in the last step (lost: why)
  // Arm camera only:
  int redraws = 0;  ///< starts drawn for this trial and rejected as unreachable
  int joint = -1;   ///< joint_limit: the joint (0-based) that held the arm, else -1
  /// Smallest singular value of the arm's Jacobian met during the trial [mixed: m, 1].
  double min_sigma = std::numeric_limits<double>::infinity();
  int damped_steps = 0;  ///< steps in which the damping near a singularity was active
};

/// All trials.
struct ClosedLoopResult {
  ClosedLoopOptions options;
  std::vector<ClosedLoopTrial> trials;
  int converged = 0;
  double median_steps = 0;           ///< over converged trials
  double median_final_error_px = 0;  ///< over all trials [px]
  double max_final_error_px = 0;     ///< over converged trials [px]

  std::array<int, kTrialOutcomes> outcomes{};  ///< trials per TrialOutcome
  // Arm camera only:
  AxesSettings axes;  ///< the axis map the loop used (camera axes into base axes)
  /// Rejected starts whose Cartesian move from the armed pose met a joint limit, per joint.
  std::array<int, 6> redraws_joint_limit{};
  int redraws_not_reached = 0;             ///< rejected starts the arm could not reach otherwise
  std::array<int, 6> joint_limit_stops{};  ///< joint_limit outcomes per joint
  int damped_trials = 0;                   ///< trials that met the damping near a singularity
  double max_linear_speed = 0;             ///< largest |v| sent to the arm [m/s]
  double max_angular_speed = 0;            ///< largest |w| sent to the arm [rad/s]

  [[nodiscard]] double convergence_rate() const {
    return trials.empty() ? 0.0
                          : static_cast<double>(converged) / static_cast<double>(trials.size());
  }
  /// Trials that ended with `outcome`.
  [[nodiscard]] int count(TrialOutcome outcome) const {
    return outcomes[static_cast<std::size_t>(outcome)];
  }
  /// All rejected starts.
  [[nodiscard]] int redraws() const;
};

/// Runs the configured law (servo.law, interaction, depth; no dead zones, unit
/// sensitivities, no normalisation, loop gain from the options) in closed loop. The board at
/// 0.8 m on the optical axis, facing the camera, is the armed view and defines s*; each trial
/// starts with the board at a seeded random displacement from it (the product's displacement
/// convention) and runs until the RMS feature error falls below converged_px. A marker that
/// leaves the image is not seen.
///
/// Free camera: every period the camera moves by the twist about the armed board centre.
/// Arm camera: the camera is on the flange at options.T_flange_camera and the board fixed in
/// the world where the camera sees it at the armed view, with the arm at options.armed_deg.
/// A start is reached by a Cartesian move of the arm from the armed pose (its speed and
/// position limits); a start the move cannot reach is redrawn from the same random stream.
/// Every frame then goes through SimRobotChain, the robot side of `run --sink sim`: the
/// twist into base axes by the axis map, the safety layer (config limits) at robot.rate_hz,
/// the arm's resolved-rate control; the next frame sees the board from the arm's forward
/// kinematics. Throws Error for bad options, a mount whose axes are not the base axes up to
/// sign (without config_axes), or a trial with no reachable start in max_draws draws.
/// `progress` is called after each trial with its index.
[[nodiscard]] ClosedLoopResult run_closed_loop(const Config& config,
                                               const ClosedLoopOptions& options,
                                               const std::function<void(int)>& progress = {});

/// The result as JSON: options, convergence rate, step and error statistics, outcomes,
/// redraws, and one entry per trial.
[[nodiscard]] nlohmann::json closed_loop_to_json(const ClosedLoopResult& result);

}  // namespace markerservo
