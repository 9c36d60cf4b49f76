#include "markerservo/eval/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/servo_controller.hpp"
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

ClosedLoopResult run_closed_loop(const Config& config, const ClosedLoopOptions& o,
                                 const std::function<void(int)>& progress) {
  if (o.trials < 1 || o.max_steps < 1 || !(o.period_s > 0) || !(o.gain > 0) ||
      !(o.converged_px > 0) || !(o.noise_px >= 0) || !(o.max_offset_m >= 0) ||
      !(o.max_angle_deg >= 0)) {
    throw Error(
        "closed loop: trials and steps must be positive, period, gain and the "
        "convergence threshold above zero, offsets and noise not negative");
  }
  Config c = config;
  c.servo.dead_zone_linear = 0;
  c.servo.dead_zone_angular = 0;
  c.servo.gain_linear = o.gain;
  c.servo.gain_angular = o.gain;
  c.servo.sensitivity = {1, 1, 1, 1, 1, 1};
  c.servo.normalise = false;

  Eigen::Isometry3d T_star = Eigen::Isometry3d::Identity();  // armed board pose in the camera
  T_star.translation() = Eigen::Vector3d(0, 0, 0.8);
  const Detection s_star = ideal_detection(c.camera, c.board, T_star);

  ClosedLoopResult result;
  result.options = o;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto random_direction = [&] {
    Eigen::Vector3d v;
    do {
      v = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    } while (v.norm() < 1e-9);
    return v.normalized();
  };
  std::vector<double> steps_converged, final_errors;
  for (int t = 0; t < o.trials; ++t) {
    ServoController controller(c, nullptr);
    if (!controller.arm(s_star)) throw Error("closed loop: cannot arm on the ideal board");
    // The start: the board displaced from the armed view by up to max_offset_m and turned
    // about its own centre by up to max_angle_deg (the product's displacement convention),
    // as if the camera had moved by the inverse.
    const double offset = o.max_offset_m * std::cbrt(unit(rng));
    const double angle = o.max_angle_deg * std::numbers::pi / 180.0 * unit(rng);
    Vector6d d0;
    d0 << offset * random_direction(), angle * random_direction();
    Eigen::Isometry3d T = apply_displacement(T_star, d0);

    ClosedLoopTrial trial;
    trial.start_offset_m = offset;
    trial.start_angle_deg = angle * 180.0 / std::numbers::pi;
    trial.start_error_px = feature_error_px(ideal_detection(c.camera, c.board, T), s_star);
    double error = trial.start_error_px;
    for (int k = 0; k < o.max_steps && !(error < o.converged_px); ++k) {
      Detection d = ideal_detection(c.camera, c.board, T);
      if (o.noise_px > 0) {
        for (MarkerObservation& m : d.markers) {
          m.uv += o.noise_px * Eigen::Vector2d(gauss(rng), gauss(rng));
        }
      }
      const ServoOutput out = controller.update(d);
      trial.steps = k + 1;
      if (!out.valid()) break;  // lost the board: a stop, not a convergence
      // The twist moves the camera as the board moved: rotation about the armed board
      // centre, translation of that centre.
      const Vector6d step = out.twist * o.period_s;
      const Eigen::Vector3d c_star = T_star.translation();
      Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
      M.linear() = exp_so3(step.tail<3>());
      M.translation() = c_star + step.head<3>() - M.linear() * c_star;
      T = M.inverse() * T;
      error = feature_error_px(ideal_detection(c.camera, c.board, T), s_star);
    }
    trial.final_error_px = error;
    trial.converged = error < o.converged_px;
    if (trial.converged) {
      ++result.converged;
      steps_converged.push_back(trial.steps);
      result.max_final_error_px = std::max(result.max_final_error_px, error);
    }
    final_errors.push_back(std::isfinite(error) ? error : 1e9);
    result.trials.push_back(trial);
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
                  {"noise_px", o.noise_px}};
  j["converged"] = r.converged;
  j["convergence_rate"] = r.convergence_rate();
  j["median_steps"] = r.median_steps;
  j["median_final_error_px"] = r.median_final_error_px;
  j["max_final_error_px"] = r.max_final_error_px;
  return j;
}

}  // namespace markerservo
