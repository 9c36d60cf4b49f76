#include "markerservo/sim/closed_loop.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/shaping/twist_shaping.hpp"
#include "markerservo/sim/sim_run.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

/// RMS distance between the board's projections at two poses, over markers seen in both;
/// infinity when fewer than three are.
double feature_error_px(const Detection& a, const Detection& b) {
  double sum = 0;
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (a.markers[i].status != MarkerStatus::found || b.markers[i].status != MarkerStatus::found) {
      continue;
    }
    sum += (a.markers[i].uv - b.markers[i].uv).squaredNorm();
    ++n;
  }
  return n < 3 ? std::numeric_limits<double>::infinity() : std::sqrt(sum / n);
}

}  // namespace

std::string_view to_string(TrialOutcome outcome) { return enum_name(outcome); }

std::string_view to_string(ClosedLoopCamera camera) { return enum_name(camera); }

std::string_view to_string(ClosedLoopTcp tcp) { return enum_name(tcp); }

Eigen::Isometry3d closed_loop_T_flange_camera() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0, 0, 0.06);
  return T;
}

int ClosedLoopResult::redraws() const {
  int n = redraws_not_reached;
  for (int j : redraws_joint_limit) n += j;
  return n;
}

namespace {

/// Where a Cartesian move ended.
struct MoveResult {
  bool reached = false;
  int joint = -1;  ///< the joint whose position limit stopped the move, else -1
};

/// Moves `arm` from where it stands to the TCP pose `goal` (base frame) along a straight line
/// with the rotation about one fixed axis, through the arm's own speed and position limits
/// and its damping near singularities; reached within 10 nm and 10 nrad. A move that has not
/// halved its error in 10 s of motion (damped at a singularity, or out of reach) gives up.
MoveResult move_tool_to(SimArm& arm, const Eigen::Isometry3d& goal) {
  // One step would cover the whole error where the speed limits allow; the later steps take
  // out what the speed limits and the damping left.
  constexpr double dt = 0.1;
  constexpr int patience = 100;  // steps of dt
  double best = std::numeric_limits<double>::infinity();
  int since_halved = 0;
  while (since_halved < patience) {
    const Eigen::Isometry3d T = arm.tool_pose();
    Vector6d e;
    e << goal.translation() - T.translation(), log_so3(goal.linear() * T.linear().transpose());
    if (e.head<3>().norm() < 1e-8 && e.tail<3>().norm() < 1e-8) return {true, -1};
    if (e.norm() < 0.5 * best) {
      best = e.norm();
      since_halved = 0;
    }
    ++since_halved;
    const ArmStep s = arm.step(e / dt, dt);
    if (s.at_joint_limit) return {false, s.limiting_joint};
  }
  return {false, -1};
}

// The armed view: the board this far along the optical axis, facing the camera [m].
constexpr double kArmedDistance = 0.8;

// A random direction is drawn again from a Gaussian vector shorter than this [1].
constexpr double kMinDirectionNorm = 1e-9;

// The final error recorded for the median when a trial ended without a defined one [px].
constexpr double kUndefinedErrorPx = 1e9;

/// Throws Error unless the options can run.
void check_options(const ClosedLoopOptions& o) {
  if (o.trials < 1 || o.max_steps < 1 || !(o.period_s > 0) || !(o.gain > 0) ||
      !(o.converged_px > 0) || !(o.noise_px >= 0) || !(o.max_offset_m >= 0) ||
      !(o.max_angle_deg >= 0) || o.max_draws < 1 || o.stall_frames < 1) {
    throw Error(
        "closed loop: trials, steps, draws and stall frames must be positive, period, gain and "
        "the convergence threshold above zero, offsets and noise not negative");
  }
}

/// The configuration the loop runs: the configured law, without dead zones (nor zones from
/// the noise), with unit sensitivities, no normalisation and the options' loop gain.
Config loop_config(const Config& config, const ClosedLoopOptions& o) {
  Config c = config;
  c.servo.dead_zone_linear = 0;
  c.servo.dead_zone_angular = 0;
  c.servo.start_sigmas = c.servo.stop_sigmas = 0;  // nor zones from the noise
  c.servo.gain_linear = o.gain;
  c.servo.gain_angular = o.gain;
  c.servo.sensitivity = {1, 1, 1, 1, 1, 1};
  c.servo.normalise = false;
  return c;
}

/// What every trial shares: the armed view and, for the camera on the arm, the arm at it
/// and the board where its camera sees it then.
struct ArmedScene {
  Eigen::Isometry3d T_star;  // armed board pose in the camera
  Detection s_star;          // the ideal detection at T_star
  Vector6d q_armed;          // the arm's joints at the armed view [rad]
  SimArm arm;                // the arm, at q_armed between trials
  Eigen::Isometry3d T_base_board;
  Eigen::Isometry3d T_camera_tool;
};

ArmedScene armed_scene(const Config& c, const ClosedLoopOptions& o) {
  Eigen::Isometry3d T_star = Eigen::Isometry3d::Identity();
  T_star.translation() = Eigen::Vector3d(0, 0, kArmedDistance);
  const Eigen::Isometry3d T_flange_tool =
      o.tcp == ClosedLoopTcp::board
          ? Eigen::Isometry3d(o.T_flange_camera * Eigen::Translation3d(T_star.translation()))
          : Eigen::Isometry3d::Identity();
  const Vector6d q_armed = SimArm::joints_from_degrees(o.armed_deg);
  SimArm arm(ArmKinematics::rv6s(T_flange_tool), q_armed, {}, o.T_flange_camera);
  const Eigen::Isometry3d T_base_board = arm.camera_pose() * T_star;
  return ArmedScene{T_star,       ideal_detection(c.camera, c.board, T_star),
                    q_armed,      std::move(arm),
                    T_base_board, o.T_flange_camera.inverse() * T_flange_tool};
}

/// The seeded draws of all trials, from one generator in a fixed order: the starts'
/// displacements and the detections' pixel noise.
class TrialDraws {
 public:
  explicit TrialDraws(std::uint64_t seed) : rng_(seed) {}

  /// A uniform draw in [0, 1).
  double unit() { return unit_(rng_); }

  /// A direction uniform over the sphere.
  Eigen::Vector3d direction() {
    Eigen::Vector3d v;
    do {
      // One draw after the other: the order of a call's arguments is the compiler's choice,
      // and the same seed must give the same trials everywhere (this is GCC's order).
      const double z = gauss_(rng_);
      const double y = gauss_(rng_);
      const double x = gauss_(rng_);
      v = Eigen::Vector3d(x, y, z);
    } while (v.norm() < kMinDirectionNorm);
    return v.normalized();
  }

  /// The ideal detection of the board at `T_camera_board`, each centre moved by Gaussian
  /// noise of `noise_px` [px] per axis.
  Detection detect(const Config& c, const Eigen::Isometry3d& T_camera_board, double noise_px) {
    Detection d = ideal_detection(c.camera, c.board, T_camera_board);
    if (noise_px > 0) {
      for (MarkerObservation& m : d.markers) {
        const double dv = gauss_(rng_);
        const double du = gauss_(rng_);
        m.uv += noise_px * Eigen::Vector2d(du, dv);
      }
    }
    return d;
  }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
};

/// Trial `t`'s start, the board pose in the camera: the board displaced from the armed view
/// by up to max_offset_m and turned about its own centre by up to max_angle_deg (the
/// product's displacement convention), as if the camera had moved by the inverse. On the
/// arm, the camera must get there: a start the arm does not reach is drawn again (counted in
/// `trial` and `result`), and the arm is left at the start. Throws Error after max_draws.
Eigen::Isometry3d draw_start(ArmedScene& s, const ClosedLoopOptions& o, int t, TrialDraws& draws,
                             ClosedLoopTrial& trial, ClosedLoopResult& result) {
  for (int draw = 0;; ++draw) {
    if (draw == o.max_draws) {
      throw Error(fmt::format(
          "closed loop: trial {}: no start the arm reaches in {} draws; lower max_offset_m "
          "({} m) or max_angle_deg ({} deg)",
          t, o.max_draws, o.max_offset_m, o.max_angle_deg));
    }
    const double offset = o.max_offset_m * std::cbrt(draws.unit());
    const double angle = o.max_angle_deg * std::numbers::pi / 180.0 * draws.unit();
    Vector6d d0;
    d0 << offset * draws.direction(), angle * draws.direction();
    const Eigen::Isometry3d T = apply_displacement(s.T_star, d0);
    trial.start_offset_m = offset;
    trial.start_angle_deg = angle * 180.0 / std::numbers::pi;
    if (o.camera != ClosedLoopCamera::arm) return T;
    s.arm.set_q(s.q_armed);
    const MoveResult move = move_tool_to(s.arm, s.T_base_board * T.inverse() * s.T_camera_tool);
    if (move.reached) return s.arm.camera_pose().inverse() * s.T_base_board;
    ++trial.redraws;
    if (move.joint >= 0) {
      ++result.redraws_joint_limit[static_cast<std::size_t>(move.joint)];
    } else {
      ++result.redraws_not_reached;
    }
  }
}

/// The free camera's motion under one step's twist: it moves as the board moved, rotation
/// about the armed board centre `c_star`, translation of that centre. Returns the board's
/// new pose in the camera.
Eigen::Isometry3d free_camera_step(const Vector6d& twist, double period_s,
                                   const Eigen::Vector3d& c_star, const Eigen::Isometry3d& T) {
  const Vector6d step = twist * period_s;
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  M.linear() = exp_so3(step.tail<3>());
  M.translation() = c_star + step.head<3>() - M.linear() * c_star;
  return M.inverse() * T;
}

/// One trial's servo loop on the arm or the free camera, from the board at `T`: steps until
/// the error is below converged_px, the board is lost, a joint limit holds the arm for
/// stall_frames or max_steps run out. Fills `trial` but for its final error and the outcomes
/// decided by it; returns the final error [px], and into `damped` whether the damping near a
/// singularity was active in the last step.
double servo_trial(const Config& c, const ClosedLoopOptions& o, const ArmedScene& s,
                   Eigen::Isometry3d T, TrialDraws& draws, ServoController& controller,
                   ClosedLoopTrial& trial, ClosedLoopResult& result, bool& damped) {
  const bool on_arm = o.camera == ClosedLoopCamera::arm;
  std::optional<SimRobotChain> chain;
  if (on_arm) chain.emplace(c, s.arm);
  std::vector<TwistCommand> commands;
  trial.start_error_px = feature_error_px(ideal_detection(c.camera, c.board, T), s.s_star);
  double error = trial.start_error_px;
  int stalled = 0;
  for (int k = 0; k < o.max_steps && !(error < o.converged_px); ++k) {
    const ServoOutput out = controller.update(draws.detect(c, T, o.noise_px));
    trial.steps = k + 1;
    trial.law_status = out.status;
    if (!out.valid()) {  // lost the board: a stop, not a convergence
      trial.outcome = TrialOutcome::lost;
      break;
    }
    if (!on_arm) {
      T = free_camera_step(out.twist, o.period_s, s.T_star.translation(), T);
      error = feature_error_px(ideal_detection(c.camera, c.board, T), s.s_star);
      continue;
    }
    commands.clear();
    const SimRobotFrame f =
        chain->frame(controller, out, k * o.period_s, (k + 1) * o.period_s, &commands);
    for (const TwistCommand& cmd : commands) {
      result.max_linear_speed = std::max(result.max_linear_speed, cmd.twist.head<3>().norm());
      result.max_angular_speed = std::max(result.max_angular_speed, cmd.twist.tail<3>().norm());
    }
    trial.min_sigma = std::min(trial.min_sigma, f.arm.sigma_min);
    damped = f.arm.damping > 0;
    trial.damped_steps += damped ? 1 : 0;
    // A joint at its limit that the command pushes further holds the whole arm still; the
    // camera then sees the same view, so the command pushes on for ever.
    const bool held = f.arm.at_joint_limit && f.q_end == f.q_start;
    stalled = held ? stalled + 1 : 0;
    T = chain->arm().camera_pose().inverse() * s.T_base_board;
    error = feature_error_px(ideal_detection(c.camera, c.board, T), s.s_star);
    if (stalled == o.stall_frames) {
      trial.outcome = TrialOutcome::joint_limit;
      trial.joint = f.arm.limiting_joint;
      break;
    }
  }
  return error;
}

/// Records a finished trial with its final `error` [px] in `result`: its outcome, and the
/// trial itself.
void tally(ClosedLoopTrial trial, double error, bool damped, const ClosedLoopOptions& o,
           ClosedLoopResult& result, std::vector<double>& steps_converged,
           std::vector<double>& final_errors) {
  trial.final_error_px = error;
  trial.converged = error < o.converged_px;
  if (trial.converged) {
    trial.outcome = TrialOutcome::converged;
    ++result.converged;
    steps_converged.push_back(trial.steps);
    result.max_final_error_px = std::max(result.max_final_error_px, error);
  } else if (trial.outcome == TrialOutcome::timeout && damped) {
    trial.outcome = TrialOutcome::singular;
  }
  ++result.outcomes[static_cast<std::size_t>(trial.outcome)];
  if (trial.outcome == TrialOutcome::joint_limit) {
    ++result.joint_limit_stops[static_cast<std::size_t>(trial.joint)];
  }
  result.damped_trials += trial.damped_steps > 0 ? 1 : 0;
  final_errors.push_back(std::isfinite(error) ? error : kUndefinedErrorPx);
  result.trials.push_back(trial);
}

}  // namespace

ClosedLoopResult run_closed_loop(const Config& config, const ClosedLoopOptions& o,
                                 const std::function<void(int)>& progress) {
  check_options(o);
  Config c = loop_config(config, o);
  ClosedLoopResult result;
  result.options = o;
  ArmedScene scene = armed_scene(c, o);
  if (o.camera == ClosedLoopCamera::arm) {
    // The twist is the camera's motion in camera axes; the robot takes base axes. A fixed map
    // can only be the mount's rotation at the armed view, where every trial ends.
    if (!o.config_axes) c.axes = axes_from_rotation(scene.arm.camera_pose().linear());
    result.axes = c.axes;
  }

  TrialDraws draws(o.seed);
  std::vector<double> steps_converged, final_errors;
  for (int t = 0; t < o.trials; ++t) {
    ServoController controller(c, nullptr);
    if (!controller.arm_over(std::span<const Detection>(&scene.s_star, 1)))
      throw Error("closed loop: cannot arm on the ideal board");
    ClosedLoopTrial trial;
    const Eigen::Isometry3d T = draw_start(scene, o, t, draws, trial, result);
    bool damped = false;
    const double error = servo_trial(c, o, scene, T, draws, controller, trial, result, damped);
    tally(trial, error, damped, o, result, steps_converged, final_errors);
    if (progress) progress(t);
  }
  result.median_steps = median(steps_converged);
  result.median_final_error_px = median(final_errors);
  return result;
}

nlohmann::json closed_loop_to_json(const ClosedLoopResult& r) {
  nlohmann::json j;
  const ClosedLoopOptions& o = r.options;
  j["options"] = {{"trials", o.trials},
                  {"seed", o.seed},
                  {"max_offset_m", o.max_offset_m},
                  {"max_angle_deg", o.max_angle_deg},
                  {"period_s", o.period_s},
                  {"gain", o.gain},
                  {"max_steps", o.max_steps},
                  {"converged_px", o.converged_px},
                  {"noise_px", o.noise_px},
                  {"camera", to_string(o.camera)}};
  if (o.camera == ClosedLoopCamera::arm) {
    j["options"]["tcp"] = to_string(o.tcp);
    j["options"]["armed_deg"] = o.armed_deg;
    j["options"]["config_axes"] = o.config_axes;
    j["options"]["stall_frames"] = o.stall_frames;
    j["axes"] = r.axes.map;
    std::vector<int> redraws(r.redraws_joint_limit.begin(), r.redraws_joint_limit.end());
    j["redraws"] = {{"total", r.redraws()},
                    {"joint_limit_per_joint", redraws},
                    {"not_reached", r.redraws_not_reached}};
    j["joint_limit_stops_per_joint"] = r.joint_limit_stops;
    j["damped_trials"] = r.damped_trials;
    j["max_linear_speed"] = r.max_linear_speed;
    j["max_angular_speed"] = r.max_angular_speed;
  }
  j["converged"] = r.converged;
  j["convergence_rate"] = r.convergence_rate();
  j["median_steps"] = r.median_steps;
  j["median_final_error_px"] = r.median_final_error_px;
  j["max_final_error_px"] = r.max_final_error_px;
  for (int k = 0; k < kTrialOutcomes; ++k) {
    const auto outcome = static_cast<TrialOutcome>(k);
    j["outcomes"][std::string(to_string(outcome))] = r.count(outcome);
  }
  nlohmann::json trials = nlohmann::json::array();
  for (const ClosedLoopTrial& t : r.trials) {
    nlohmann::json e = {
        {"outcome", to_string(t.outcome)},        {"steps", t.steps},
        {"start_error_px", t.start_error_px},     {"final_error_px", t.final_error_px},
        {"start_offset_m", t.start_offset_m},     {"start_angle_deg", t.start_angle_deg},
        {"law_status", status_name(t.law_status)}};
    if (o.camera == ClosedLoopCamera::arm) {
      e["redraws"] = t.redraws;
      e["min_sigma"] = t.min_sigma;
      e["damped_steps"] = t.damped_steps;
      if (t.joint >= 0) e["joint"] = fmt::format("J{}", t.joint + 1);
    }
    trials.push_back(e);
  }
  j["trials"] = trials;
  return j;
}

}  // namespace markerservo
