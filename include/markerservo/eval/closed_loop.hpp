#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "markerservo/config/config.hpp"

namespace markerservo {

/// The closed-loop check of the control law: a camera that moves by the commanded twist,
/// looking at a board fixed in the world, from random offsets back to the armed view.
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
};

/// One trial.
struct ClosedLoopTrial {
  bool converged = false;
  int steps = 0;               ///< steps taken
  double start_error_px = 0;   ///< RMS feature error at the start [px]
  double final_error_px = 0;   ///< RMS feature error at the end [px]
  double start_offset_m = 0;   ///< |translation| of the start offset [m]
  double start_angle_deg = 0;  ///< rotation angle of the start offset [deg]
};

/// All trials.
struct ClosedLoopResult {
  ClosedLoopOptions options;
  std::vector<ClosedLoopTrial> trials;
  int converged = 0;
  double median_steps = 0;           ///< over converged trials
  double median_final_error_px = 0;  ///< over all trials [px]
  double max_final_error_px = 0;     ///< over converged trials [px]

  [[nodiscard]] double convergence_rate() const {
    return trials.empty() ? 0.0
                          : static_cast<double>(converged) / static_cast<double>(trials.size());
  }
};

/// Runs the configured law (servo.law, interaction, depth; no dead zones, loop gain from the
/// options) in closed loop with a free-flying camera: the board at the armed pose of the
/// synthetic scenarios (0.8 m, facing the camera) defines s*; each trial starts with the
/// board at a seeded random displacement from it, and every period the camera moves by the twist
/// about the board centre, until the RMS feature error falls below converged_px. A marker that
/// leaves the image is not seen. `progress` is called after each trial with its index.
[[nodiscard]] ClosedLoopResult run_closed_loop(const Config& config,
                                               const ClosedLoopOptions& options,
                                               const std::function<void(int)>& progress = {});

/// The result as JSON: options, convergence rate, step and error statistics.
[[nodiscard]] nlohmann::json closed_loop_to_json(const ClosedLoopResult& result);

}  // namespace markerservo
