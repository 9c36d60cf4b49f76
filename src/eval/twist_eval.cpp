#include "markerservo/eval/twist_eval.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"
#include "markerservo/servo_controller.hpp"

namespace markerservo {
namespace {

constexpr std::array<const char*, 6> kAxes{"x", "y", "z", "rx", "ry", "rz"};

/// Per axis, the largest value minus the smallest.
Vector6d range_of(const std::vector<Vector6d>& values) {
  if (values.empty()) return Vector6d::Zero();
  Vector6d lo = values.front(), hi = values.front();
  for (const Vector6d& v : values) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return hi - lo;
}

/// An axis's motion in its unit: "4.1 mm" or "1.8 deg".
std::string motion_text(int axis, double value) {
  return axis < 3 ? fmt::format("{:.1f} mm", 1000 * value)
                  : fmt::format("{:.1f} deg", value * 180 / std::numbers::pi);
}

/// Per axis, the gain times the axis's sensitivity [1/s].
Vector6d axis_gains(const ServoSettings& servo) {
  Vector6d g;
  for (int i = 0; i < 6; ++i) {
    g[i] = (i < 3 ? servo.gain_linear : servo.gain_angular) *
           servo.sensitivity[static_cast<std::size_t>(i)];
  }
  return g;
}

/// Six values in their axes' display units, "-" for NaN: translations scaled by `linear`,
/// rotations by `angular`.
std::string axis_values(const Vector6d& v, double linear, double angular, const char* format) {
  std::string out;
  for (int i = 0; i < 6; ++i) {
    out += i ? " " : "";
    out += std::isfinite(v[i])
               ? fmt::format(fmt::runtime(format), v[i] * (i < 3 ? linear : angular))
               : "-";
  }
  return out;
}

}  // namespace

std::string not_measurable_reason(const TwistRegression& r, int i,
                                  const TwistRegressionOptions& options) {
  if (r.measurable[static_cast<std::size_t>(i)]) return {};
  if (r.samples < options.min_samples) {
    return fmt::format("{} frames with a command, at least {} needed", r.samples,
                       options.min_samples);
  }
  if (r.moved_with[static_cast<std::size_t>(i)] >= 0) {
    return fmt::format("{} moved together with {} (correlation {:.2f})",
                       kAxes[static_cast<std::size_t>(i)],
                       kAxes[static_cast<std::size_t>(r.moved_with[static_cast<std::size_t>(i)])],
                       r.correlation[i]);
  }
  const double min_range = i < 3 ? options.min_linear_range : options.min_angular_range;
  return fmt::format("{} moved {}, at least {} needed", kAxes[static_cast<std::size_t>(i)],
                     motion_text(i, r.range[i]), motion_text(i, min_range));
}

std::string twist_summary(const TwistRegression& r) {
  if (!r.any_measurable()) {
    if (r.samples < TwistRegressionOptions{}.min_samples) {
      return "cannot be computed: " + not_measurable_reason(r, 0);
    }
    std::vector<std::string> why;
    for (int i = 0; i < 6; ++i) why.push_back(not_measurable_reason(r, i));
    return fmt::format("cannot be computed: no axis moved enough on its own ({})",
                       fmt::join(why, "; "));
  }
  double own_min = 1e9, r2_min = 1e9;
  std::vector<std::string> axes;
  for (int i = 0; i < 6; ++i) {
    if (!r.measurable[static_cast<std::size_t>(i)]) continue;
    own_min = std::min(own_min, r.beta(i, i));
    r2_min = std::min(r2_min, r.r_squared[i]);
    axes.emplace_back(kAxes[static_cast<std::size_t>(i)]);
  }
  return fmt::format(
      "own coefficient >= {:.3f}, cross <= {:.3f}, R-squared >= {:.3f} over {} (the axes that "
      "moved enough)",
      own_min, r.max_leak(), r2_min, fmt::join(axes, ", "));
}

double TwistRegression::max_cross(int i) const {
  double m = 0;
  for (int j = 0; j < 6; ++j) {
    if (j != i) m = std::max(m, std::abs(beta(i, j)));
  }
  return m;
}

double TwistRegression::max_leak() const {
  double m = 0;
  for (int j = 0; j < 6; ++j) {
    if (!measurable[static_cast<std::size_t>(j)]) continue;
    for (int i = 0; i < 6; ++i) {
      // A commanded axis whose own true axis moved with the measured ones follows them too:
      // that is not a leak.
      if (i != j && moved_with[static_cast<std::size_t>(i)] < 0) {
        m = std::max(m, std::abs(beta(i, j)));
      }
    }
  }
  return m;
}

bool TwistRegression::any_measurable() const {
  return std::any_of(measurable.begin(), measurable.end(), [](bool m) { return m; });
}

TwistRegression regress_twist(const std::vector<Vector6d>& commanded,
                              const std::vector<Vector6d>& truth,
                              const TwistRegressionOptions& options) {
  if (commanded.size() != truth.size()) {
    throw Error(fmt::format("twist regression: {} commanded twists but {} true displacements",
                            commanded.size(), truth.size()));
  }
  TwistRegression r;
  const int n = static_cast<int>(commanded.size());
  r.samples = n;
  r.range = range_of(truth);
  if (n < 8) return r;
  Eigen::MatrixXd X(n, 6), Y(n, 6);
  for (int k = 0; k < n; ++k) {
    X.row(k) = truth[k].transpose();
    Y.row(k) = commanded[k].transpose();
  }
  // Standardise every column; an axis that did not vary stays out of the fit.
  const auto standardise = [n](Eigen::MatrixXd& M, std::array<bool, 6>& varied) {
    for (int j = 0; j < 6; ++j) {
      const double mean = M.col(j).mean();
      M.col(j).array() -= mean;
      const double sd = std::sqrt(M.col(j).squaredNorm() / (n - 1));
      varied[j] = sd > 1e-12;
      if (varied[j]) M.col(j) /= sd;
    }
  };
  std::array<bool, 6> y_varied{};
  standardise(X, r.moved);
  standardise(Y, y_varied);
  std::vector<int> cols;
  for (int j = 0; j < 6; ++j) {
    const double min_range = j < 3 ? options.min_linear_range : options.min_angular_range;
    r.measurable[j] = r.moved[j] && n >= options.min_samples && r.range[j] >= min_range;
  }
  // Axes that moved together (a sway is a turn and a shift at once) cannot be told apart by
  // the fit: their coefficients grow large with opposite signs. The axis most explained by
  // the others (largest variance inflation, the diagonal of the inverse correlation matrix)
  // leaves the fit until every one left moved enough on its own.
  while (true) {
    std::vector<int> in;
    for (int j = 0; j < 6; ++j) {
      if (r.measurable[j]) in.push_back(j);
    }
    if (in.size() < 2) break;
    const int m = static_cast<int>(in.size());
    Eigen::MatrixXd C(m, m);
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b < m; ++b) C(a, b) = X.col(in[a]).dot(X.col(in[b])) / (n - 1);
    }
    const Eigen::VectorXd vif = C.completeOrthogonalDecomposition().pseudoInverse().diagonal();
    Eigen::Index worst = 0;
    if (vif.maxCoeff(&worst) <= options.max_inflation) break;
    // Name the axis it moved with most alike.
    int with = -1;
    for (int b = 0; b < m; ++b) {
      if (b != worst && (with < 0 || std::abs(C(worst, b)) > std::abs(C(worst, with)))) with = b;
    }
    const int j = in[static_cast<std::size_t>(worst)];
    r.measurable[j] = false;
    r.moved_with[j] = in[static_cast<std::size_t>(with)];
    r.correlation[j] = C(worst, with);
  }
  for (int j = 0; j < 6; ++j) {
    if (r.measurable[j]) cols.push_back(j);
  }

  if (cols.empty()) return r;
  Eigen::MatrixXd Xs(n, static_cast<int>(cols.size()));
  for (std::size_t c = 0; c < cols.size(); ++c) Xs.col(static_cast<int>(c)) = X.col(cols[c]);
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(Xs);
  for (int i = 0; i < 6; ++i) {
    if (!y_varied[i]) continue;
    const Eigen::VectorXd b = qr.solve(Y.col(i));
    for (std::size_t c = 0; c < cols.size(); ++c) r.beta(i, cols[c]) = b[static_cast<int>(c)];
    const double ss_res = (Y.col(i) - Xs * b).squaredNorm();
    const double ss_tot = Y.col(i).squaredNorm();
    r.r_squared[i] = ss_tot > 0 ? 1.0 - ss_res / ss_tot : 0.0;
  }
  return r;
}

std::vector<bool> still_frames(const std::vector<Vector6d>& truth, const StillOptions& options) {
  const int n = static_cast<int>(truth.size());
  std::vector<bool> near(truth.size()), still(truth.size(), false);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    near[k] = truth[k].head<3>().cwiseAbs().maxCoeff() <= options.linear &&
              truth[k].tail<3>().cwiseAbs().maxCoeff() <= options.angular;
  }
  for (int k = 0; k < n; ++k) {
    bool all = true;
    for (int j = std::max(0, k - options.window); j <= std::min(n - 1, k + options.window); ++j) {
      all = all && near[static_cast<std::size_t>(j)];
    }
    still[static_cast<std::size_t>(k)] = all;
  }
  return still;
}

Feel measure_feel(const std::vector<Vector6d>& twist, const std::vector<Vector6d>& truth,
                  const std::vector<double>& time, const Vector6d& gain, const Vector6d& zone,
                  const FeelOptions& options) {
  if (twist.size() != truth.size() || time.size() != truth.size()) {
    throw Error(fmt::format("feel: {} commands, {} true displacements and {} times", twist.size(),
                            truth.size(), time.size()));
  }
  Feel f;
  const int n = static_cast<int>(truth.size());
  if (n < 2) return f;
  std::vector<double> periods;
  for (int k = 1; k < n; ++k) periods.push_back(time[k] - time[k - 1]);
  std::nth_element(periods.begin(),
                   periods.begin() + static_cast<std::ptrdiff_t>(periods.size() / 2),
                   periods.end());
  const double dt = periods[periods.size() / 2];
  if (!(dt > 0)) return f;
  f.frame_ms = 1000 * dt;
  const auto valid = [&](int k) { return twist[static_cast<std::size_t>(k)].allFinite(); };
  const StillOptions still;
  const TwistRegressionOptions ranges;
  const Vector6d range = range_of(truth);
  for (int j = 0; j < 6; ++j) {
    const bool linear = j < 3;
    const auto c = [&](int k) { return twist[static_cast<std::size_t>(k)][j]; };
    const auto d = [&](int k) { return truth[static_cast<std::size_t>(k)][j]; };

    // Jitter: what changes from frame to frame beyond what the board's motion asks for.
    const double slow = linear ? options.slow_linear : options.slow_angular;
    double sum = 0;
    for (int k = 1; k < n; ++k) {
      if (!valid(k) || !valid(k - 1) || c(k) == 0 || c(k - 1) == 0) continue;
      if (std::abs(d(k) - d(k - 1)) > slow * dt) continue;
      const double e = (c(k) - c(k - 1)) - gain[j] * (d(k) - d(k - 1));
      sum += e * e;
      ++f.jitter_frames[static_cast<std::size_t>(j)];
    }
    if (f.jitter_frames[static_cast<std::size_t>(j)] > 0) {
      f.jitter[j] = std::sqrt(sum / f.jitter_frames[static_cast<std::size_t>(j)]);
    }

    // Lag: the shift of the true displacement that the command follows best.
    if (range[j] >= (linear ? ranges.min_linear_range : ranges.min_angular_range)) {
      std::vector<double> corr;
      for (int s = -options.max_lag; s <= options.max_lag; ++s) {
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        int m = 0;
        for (int k = std::max(0, s); k < std::min(n, n + s); ++k) {
          if (!valid(k)) continue;
          // Against what a controller without delay commands (the dead zone cut off), so the
          // zone's knee does not read as a delay.
          const double x = std::copysign(std::max(0.0, std::abs(d(k - s)) - zone[j]), d(k - s));
          const double y = c(k);
          sx += x;
          sy += y;
          sxx += x * x;
          syy += y * y;
          sxy += x * y;
          ++m;
        }
        const double vx = sxx - sx * sx / std::max(1, m), vy = syy - sy * sy / std::max(1, m);
        corr.push_back(m > 8 && vx > 0 && vy > 0 ? (sxy - sx * sy / m) / std::sqrt(vx * vy) : -2.0);
      }
      const auto peak = std::max_element(corr.begin(), corr.end());
      if (*peak > 0) {
        const auto i = static_cast<std::size_t>(peak - corr.begin());
        double lag = static_cast<double>(i) - options.max_lag;
        if (i > 0 && i + 1 < corr.size()) {
          const double a = corr[i - 1], b = corr[i], e = corr[i + 1];
          const double curvature = a - 2 * b + e;
          if (curvature < 0) lag += 0.5 * (a - e) / curvature;
        }
        f.lag_frames[j] = lag;
      }
    }

    // Threshold: where a command starts as the board moves away along this axis alone.
    std::vector<double> at_onset;
    for (int k = options.rest_frames; k < n; ++k) {
      if (!valid(k) || c(k) == 0) continue;
      bool rested = true;
      for (int r = 1; r <= options.rest_frames && rested; ++r) {
        rested = valid(k - r) && c(k - r) == 0;
      }
      if (!rested || k + options.rest_frames >= n) continue;
      // A start that lasts while the board keeps moving away: noise at rest that flickers a
      // command on for a frame or two is creep, not a threshold.
      bool sustained = true;
      for (int r = 1; r <= options.rest_frames && sustained; ++r) {
        sustained = valid(k + r) && c(k + r) * c(k) > 0;
      }
      const bool away = sustained && c(k) * d(k) > 0 &&
                        std::abs(d(k + options.rest_frames)) > std::abs(d(k)) &&
                        std::abs(d(k)) > std::abs(d(k - options.rest_frames));
      bool alone = true;
      for (int o = 0; o < 6; ++o) {
        if (o == j) continue;
        alone = alone && std::abs(truth[static_cast<std::size_t>(k)][o]) <=
                             (o < 3 ? still.linear : still.angular);
      }
      if (away && alone) at_onset.push_back(std::abs(d(k)));
    }
    f.onsets[static_cast<std::size_t>(j)] = static_cast<int>(at_onset.size());
    if (!at_onset.empty()) {
      std::sort(at_onset.begin(), at_onset.end());
      const std::size_t m = at_onset.size();
      f.threshold[j] = m % 2 == 1 ? at_onset[m / 2] : 0.5 * (at_onset[m / 2 - 1] + at_onset[m / 2]);
    }
  }
  return f;
}

ServoSettings thesis_servo(const ServoSettings& configured) {
  ServoSettings s = configured;
  s.law = LawKind::triangles;
  s.interaction = InteractionAt::desired;
  s.depth = DepthMode::constant;
  return s;
}

TwistEval evaluate_twist(const std::vector<Detection>& detections,
                         const std::vector<FrameTruth>& truth, const Config& config,
                         const ServoSettings& servo, const std::string& label) {
  if (detections.size() != truth.size()) {
    throw Error(fmt::format("twist evaluation: {} frames of detections but {} of truth",
                            detections.size(), truth.size()));
  }
  Config c = config;
  c.servo = servo;
  ServoController controller(c, nullptr);
  TwistEval e;
  e.label = label;
  e.servo = servo;
  std::vector<Vector6d> commanded, true_valid;
  std::optional<Eigen::Isometry3d> T_armed;  // the true pose over the arming window
  for (std::size_t k = 0; k < detections.size(); ++k) {
    if (e.arm_frame < 0) {
      if (!controller.arm(detections[k])) continue;
      e.arm_frame = static_cast<int>(k);
    }
    const ServoOutput out = controller.update(detections[k]);
    if (!T_armed) {
      if (!controller.armed()) {
        if (!controller.arming()) e.arm_frame = -1;  // arming failed: try again
        continue;
      }
      // The controller averaged the frames from arm_frame to this one; so is the truth.
      std::vector<Eigen::Isometry3d> window;
      for (std::size_t j = static_cast<std::size_t>(e.arm_frame); j <= k; ++j) {
        window.push_back(truth[j].T_camera_board);
      }
      T_armed = robust_mean_pose(window, 1e9, 1e9);
    }
    const Vector6d d = board_displacement(*T_armed, truth[k].T_camera_board);
    ++e.frames;
    e.time.push_back(truth[k].time);
    e.phase.push_back(truth[k].phase);
    e.truth.push_back(d);
    if (out.valid()) {
      ++e.valid;
      e.twist.push_back(out.twist);
      commanded.push_back(out.twist);
      true_valid.push_back(d);
    } else {
      e.twist.push_back(Vector6d::Constant(std::numeric_limits<double>::quiet_NaN()));
    }
  }
  e.regression = regress_twist(commanded, true_valid);
  const std::vector<bool> still = still_frames(e.truth);
  for (std::size_t k = 0; k < still.size(); ++k) {
    if (!still[k]) continue;
    ++e.creep.still;
    // An invalid frame commands nothing (the safety layer halts).
    if (!e.twist[k].allFinite()) continue;
    e.creep.largest = e.creep.largest.cwiseMax(e.twist[k].cwiseAbs());
    if ((e.twist[k].array() != 0).any()) ++e.creep.commanding;
  }
  Vector6d zone;
  zone << Eigen::Vector3d::Constant(servo.dead_zone_linear),
      Eigen::Vector3d::Constant(servo.dead_zone_angular);
  e.feel = measure_feel(e.twist, e.truth, e.time, axis_gains(servo), zone);
  return e;
}

std::vector<TwistEval> evaluate_laws(const std::vector<Detection>& detections,
                                     const std::vector<FrameTruth>& truth, const Config& config) {
  std::vector<TwistEval> evals;
  evals.push_back(evaluate_twist(detections, truth, config, config.servo,
                                 fmt::format("{} (configured)", enum_name(config.servo.law))));
  for (const LawKind law :
       {LawKind::pose, LawKind::least_squares, LawKind::triangles, LawKind::geometric}) {
    if (config.servo.law == law) continue;
    ServoSettings s = config.servo;
    s.law = law;
    evals.push_back(evaluate_twist(detections, truth, config, s, std::string(enum_name(law))));
  }
  evals.push_back(evaluate_twist(detections, truth, config, thesis_servo(config.servo),
                                 "thesis: triangles, L at desired, constant depth"));
  return evals;
}

void append_twist_report(const std::vector<TwistEval>& evals, const std::filesystem::path& dir) {
  const std::filesystem::path md_path = dir / "report.md";
  std::ofstream md(md_path, std::ios::app);
  md << "\n## Twist check\n\nEach commanded axis of the controller twist regressed on the six "
        "axes of the board's true displacement from the armed pose (standardised "
        "coefficients: own axis 1, others 0 for a perfect controller).\n\n"
     << twist_tables(evals);
  if (!evals.empty() && !evals.front().time.empty()) {
    write_twist_plot(evals.front(), dir / "twist_timeline.png");
    md << "\n![commanded twist against the true displacement](twist_timeline.png)\n";
  }
  md << "\n## Feel\n\nWhat the operator feels (jitter over slow motion, lag by "
        "cross-correlation, threshold at the onsets of a command from rest):\n\n"
     << feel_tables(evals);
  if (!evals.empty() && write_feel_threshold_plot(evals.front(), dir / "feel_threshold.png")) {
    md << "\n![command against the true displacement around the threshold]"
          "(feel_threshold.png)\n";
  }
  if (!md) throw Failure(fmt::format("{}: cannot write this file", md_path.string()));
}

std::string twist_tables(const std::vector<TwistEval>& evals) {
  std::string md;
  md +=
      "| law | frames with a command | own coefficient x y z rx ry rz | worst cross | "
      "R-squared x y z rx ry rz | creep: still frames with a command | largest there |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const TwistEval& e : evals) {
    const TwistRegression& r = e.regression;
    // An axis that did not move enough has no figure: "-", not a number that means nothing.
    std::string own, r2;
    for (int i = 0; i < 6; ++i) {
      const bool m = r.measurable[static_cast<std::size_t>(i)];
      own += fmt::format("{}{}", i ? " " : "", m ? fmt::format("{:.3f}", r.beta(i, i)) : "-");
      r2 += fmt::format("{}{}", i ? " " : "", m ? fmt::format("{:.3f}", r.r_squared[i]) : "-");
    }
    const Creep& c = e.creep;
    md += fmt::format(
        "| {} | {} of {} | {} | {} | {} | {} | {} |\n", e.label, e.valid, e.frames, own,
        r.any_measurable() ? fmt::format("{:.3f}", r.max_leak()) : "-", r2,
        c.still > 0 ? fmt::format("{:.1f} % of {}", 100 * c.share(), c.still) : "no still frame",
        c.still > 0 ? fmt::format("{:.4f} m/s, {:.4f} rad/s", c.largest.head<3>().maxCoeff(),
                                  c.largest.tail<3>().maxCoeff())
                    : "-");
  }
  if (!evals.empty()) {
    const TwistRegression& r = evals.front().regression;
    std::vector<std::string> why;
    for (int i = 0; i < 6 && r.any_measurable(); ++i) {
      const std::string reason = not_measurable_reason(r, i);
      if (!reason.empty()) why.push_back(reason);
    }
    if (!r.any_measurable()) {
      md += fmt::format("\n\"-\": the figures {}.\n", twist_summary(r));
    } else if (!why.empty()) {
      md += fmt::format("\n\"-\": not computed ({}).\n", fmt::join(why, "; "));
    }
  }
  if (evals.empty()) return md;
  const TwistEval& e = evals.front();
  md += fmt::format(
      "\nStandardised coefficients of {} (rows: commanded axis; columns: true displacement "
      "axis; the identity is perfect):\n\n| commanded | x | y | z | rx | ry | rz | R-squared |\n"
      "|---|---|---|---|---|---|---|---|\n",
      e.label);
  for (int i = 0; i < 6; ++i) {
    md += fmt::format("| {} |", kAxes[i]);
    for (int j = 0; j < 6; ++j) md += fmt::format(" {:.3f} |", e.regression.beta(i, j));
    md += fmt::format(" {:.3f} |\n", e.regression.r_squared[i]);
  }
  return md;
}

std::string feel_tables(const std::vector<TwistEval>& evals) {
  constexpr double kDegree = 180 / std::numbers::pi;
  std::string md =
      "| law | creep | jitter x y z [mm/s], rx ry rz [deg/s] | lag x y z rx ry rz [frames] | "
      "lag [ms] | threshold x y z [mm], rx ry rz [deg] |\n|---|---|---|---|---|---|\n";
  for (const TwistEval& e : evals) {
    const Feel& f = e.feel;
    md += fmt::format(
        "| {} | {} | {} | {} | {} | {} |\n", e.label,
        e.creep.still > 0 ? fmt::format("{:.1f} % of {}", 100 * e.creep.share(), e.creep.still)
                          : "no still frame",
        axis_values(f.jitter, 1000, kDegree, "{:.2f}"), axis_values(f.lag_frames, 1, 1, "{:.2f}"),
        axis_values(f.lag_ms(), 1, 1, "{:.0f}"), axis_values(f.threshold, 1000, kDegree, "{:.1f}"));
  }
  md +=
      "\n\"-\": no figure (jitter: no slow frame with a command; lag: the axis moved less than "
      "the twist check needs; threshold: no command started from rest along that axis "
      "alone).\n";
  return md;
}

bool write_feel_threshold_plot(const TwistEval& e, const std::filesystem::path& png) {
  constexpr double kDegree = 180 / std::numbers::pi;
  const Vector6d gain = axis_gains(e.servo);
  const PlotColour colours[3] = {{0.85, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.3, 0.85}};
  std::vector<cv::Mat> panels;
  bool any = false;
  for (int half = 0; half < 2; ++half) {
    const double scale = half == 0 ? 1000 : kDegree;
    LinePlot plot;
    plot.title = half == 0 ? "Translation: command against the true displacement, on the way out"
                           : "Rotation: command against the true displacement, on the way out";
    plot.x_label = half == 0 ? "true displacement [mm]" : "true displacement [deg]";
    plot.y_label = half == 0 ? "command [mm/s]" : "command [deg/s]";
    plot.x_min = 0;
    plot.x_max = half == 0 ? 25 : 5;
    plot.y_min = 0;
    plot.y_max = plot.x_max * std::max(gain.segment<3>(3 * half).maxCoeff(), 1e-6);
    plot.width = 1000;
    plot.height = 420;
    for (int a = 0; a < 3; ++a) {
      const int j = 3 * half + a;
      const std::string phase = std::string("ramp-") + kAxes[static_cast<std::size_t>(j)];
      // The phase's frames up to its largest displacement: the way out.
      std::vector<std::size_t> frames;
      for (std::size_t k = 0; k < e.phase.size(); ++k) {
        if (e.phase[k] == phase) frames.push_back(k);
      }
      if (frames.empty()) continue;
      std::size_t peak = 0;
      for (std::size_t i = 0; i < frames.size(); ++i) {
        if (std::abs(e.truth[frames[i]][j]) > std::abs(e.truth[frames[peak]][j])) peak = i;
      }
      const double sign = e.truth[frames[peak]][j] < 0 ? -1.0 : 1.0;
      LineSeries cmd{
          fmt::format("{} command", kAxes[static_cast<std::size_t>(j)]), colours[a], {}, {}, 1.8};
      LineSeries ideal{"", colours[a], {}, {}, 0.6};
      for (std::size_t i = 0; i <= peak; ++i) {
        const std::size_t k = frames[i];
        const double x = sign * e.truth[k][j] * scale;
        cmd.x.push_back(x);
        cmd.y.push_back(e.twist[k].allFinite() ? sign * e.twist[k][j] * scale
                                               : std::numeric_limits<double>::quiet_NaN());
        ideal.x.push_back(x);
        ideal.y.push_back(gain[j] * x);
      }
      plot.series.push_back(std::move(ideal));
      plot.series.push_back(std::move(cmd));
      any = true;
    }
    const std::filesystem::path part = png.string() + fmt::format(".part{}.png", half);
    write_line_plot(plot, part);
    panels.push_back(cv::imread(part.string(), cv::IMREAD_COLOR));
    std::filesystem::remove(part);
    if (panels.back().empty())
      throw Failure(fmt::format("{}: cannot read back the plot", part.string()));
  }
  if (!any) return false;
  cv::Mat both;
  cv::vconcat(panels, both);
  if (!cv::imwrite(png.string(), both)) {
    throw Failure(fmt::format("{}: cannot write this file", png.string()));
  }
  return true;
}

void write_twist_plot(const TwistEval& e, const std::filesystem::path& png) {
  if (e.time.empty()) throw Error("twist plot: no frames after arming");
  // One plot of six normalised traces: each axis's command and its true displacement times
  // the gain, offset vertically so the axes do not overlap.
  LinePlot plot;
  plot.title =
      "Twist (thick), gain x true displacement (thin): " + std::string(enum_name(e.servo.law));
  plot.x_label = "time [s]";
  plot.y_label = "axis (each scaled to its largest true value)";
  plot.x_min = e.time.front();
  plot.x_max = std::max(e.time.back(), plot.x_min + 1e-3);
  // Each trace spans its offset +-0.98 (clamped below): rz, the lowest at offset 0, reaches
  // -0.98 and x, the highest at 10, 10.98; the axes hold both with a margin.
  plot.y_min = -1.1;
  plot.y_max = 10.0 + 1.1;
  plot.height = 700;
  const PlotColour colours[6] = {{0.85, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.3, 0.85},
                                 {0.8, 0.5, 0.1},  {0.5, 0.2, 0.7}, {0.1, 0.6, 0.7}};
  for (int axis = 0; axis < 6; ++axis) {
    const double gain = (axis < 3 ? e.servo.gain_linear : e.servo.gain_angular) *
                        e.servo.sensitivity[static_cast<std::size_t>(axis)];
    double peak = 1e-9;
    for (const Vector6d& d : e.truth) peak = std::max(peak, std::abs(gain * d[axis]));
    const double offset = 2.0 * (5 - axis);
    LineSeries cmd{fmt::format("{} ({:.3g} {})", kAxes[axis], peak, axis < 3 ? "m/s" : "rad/s"),
                   colours[axis],
                   e.time,
                   {},
                   1.4};
    LineSeries tru{"", colours[axis], e.time, {}, 0.6};
    for (std::size_t k = 0; k < e.time.size(); ++k) {
      cmd.y.push_back(offset + std::clamp(0.9 * e.twist[k][axis] / peak, -0.98, 0.98));
      tru.y.push_back(offset + std::clamp(0.9 * gain * e.truth[k][axis] / peak, -0.98, 0.98));
    }
    plot.series.push_back(std::move(tru));
    plot.series.push_back(std::move(cmd));
    plot.y_reference.push_back(offset);
  }
  write_line_plot(plot, png);
}

nlohmann::json twist_to_json(const std::vector<TwistEval>& evals) {
  nlohmann::json out = nlohmann::json::array();
  for (const TwistEval& e : evals) {
    nlohmann::json j;
    j["label"] = e.label;
    j["law"] = enum_name(e.servo.law);
    j["interaction"] = enum_name(e.servo.interaction);
    j["depth"] = enum_name(e.servo.depth);
    j["arm_frame"] = e.arm_frame;
    j["frames"] = e.frames;
    j["valid"] = e.valid;
    j["axes"] = kAxes;
    nlohmann::json beta = nlohmann::json::array();
    for (int i = 0; i < 6; ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (int k = 0; k < 6; ++k) row.push_back(e.regression.beta(i, k));
      beta.push_back(row);
    }
    j["beta"] = beta;
    j["r_squared"] =
        std::vector<double>(e.regression.r_squared.data(), e.regression.r_squared.data() + 6);
    j["samples"] = e.regression.samples;
    j["creep"] = {
        {"still_frames", e.creep.still},
        {"commanding", e.creep.commanding},
        {"share", e.creep.share()},
        {"largest", std::vector<double>(e.creep.largest.data(), e.creep.largest.data() + 6)}};
    const Feel& f = e.feel;
    const auto six = [](const Vector6d& v) { return std::vector<double>(v.data(), v.data() + 6); };
    j["feel"] = {{"jitter", six(f.jitter)},
                 {"jitter_frames", f.jitter_frames},
                 {"lag_frames", six(f.lag_frames)},
                 {"lag_ms", six(f.lag_ms())},
                 {"frame_ms", f.frame_ms},
                 {"threshold", six(f.threshold)},
                 {"onsets", f.onsets}};
    out.push_back(j);
  }
  return out;
}

}  // namespace markerservo
