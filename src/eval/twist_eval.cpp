#include "markerservo/eval/twist_eval.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"
#include "markerservo/servo_controller.hpp"

namespace markerservo {
namespace {

constexpr std::array<const char*, 6> kAxes{"x", "y", "z", "rx", "ry", "rz"};

}  // namespace

double TwistRegression::max_cross(int i) const {
  double m = 0;
  for (int j = 0; j < 6; ++j) {
    if (j != i) m = std::max(m, std::abs(beta(i, j)));
  }
  return m;
}

TwistRegression regress_twist(const std::vector<Vector6d>& commanded,
                              const std::vector<Vector6d>& truth) {
  if (commanded.size() != truth.size()) {
    throw Error(fmt::format("twist regression: {} commanded twists but {} true displacements",
                            commanded.size(), truth.size()));
  }
  TwistRegression r;
  const int n = static_cast<int>(commanded.size());
  r.samples = n;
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
    if (r.moved[j]) cols.push_back(j);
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

ServoConfig thesis_servo(const ServoConfig& configured) {
  ServoConfig s = configured;
  s.law = "triangles";
  s.interaction = "desired";
  s.depth = "constant";
  return s;
}

TwistEval evaluate_twist(const std::vector<Detection>& detections,
                         const std::vector<FrameTruth>& truth, const Config& config,
                         const ServoConfig& servo, const std::string& label) {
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
  for (std::size_t k = 0; k < detections.size(); ++k) {
    if (e.arm_frame < 0) {
      if (!controller.arm(detections[k])) continue;
      e.arm_frame = static_cast<int>(k);
    }
    const ServoOutput out = controller.update(detections[k]);
    const Vector6d d = board_displacement(
        truth[static_cast<std::size_t>(e.arm_frame)].T_camera_board, truth[k].T_camera_board);
    ++e.frames;
    e.time.push_back(truth[k].time);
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
  return e;
}

std::vector<TwistEval> evaluate_laws(const std::vector<Detection>& detections,
                                     const std::vector<FrameTruth>& truth, const Config& config) {
  std::vector<TwistEval> evals;
  evals.push_back(
      evaluate_twist(detections, truth, config, config.servo, config.servo.law + " (configured)"));
  for (const char* law : {"pose", "least_squares", "triangles", "geometric"}) {
    if (config.servo.law == law) continue;
    ServoConfig s = config.servo;
    s.law = law;
    evals.push_back(evaluate_twist(detections, truth, config, s, law));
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
  if (!md) throw Error(fmt::format("{}: cannot write this file", md_path.string()));
}

std::string twist_tables(const std::vector<TwistEval>& evals) {
  std::string md;
  md +=
      "| law | frames with a command | own coefficient x y z rx ry rz | worst cross | "
      "R-squared x y z rx ry rz |\n|---|---|---|---|---|\n";
  for (const TwistEval& e : evals) {
    const TwistRegression& r = e.regression;
    std::string own, r2;
    double cross = 0;
    for (int i = 0; i < 6; ++i) {
      own += fmt::format("{}{:.3f}", i ? " " : "", r.beta(i, i));
      r2 += fmt::format("{}{:.3f}", i ? " " : "", r.r_squared[i]);
      cross = std::max(cross, r.max_cross(i));
    }
    md += fmt::format("| {} | {} of {} | {} | {:.3f} | {} |\n", e.label, e.valid, e.frames, own,
                      cross, r2);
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

void write_twist_plot(const TwistEval& e, const std::filesystem::path& png) {
  if (e.time.empty()) throw Error("twist plot: no frames after arming");
  // One plot of six normalised traces: each axis's command and its true displacement times
  // the gain, offset vertically so the axes do not overlap.
  LinePlot plot;
  plot.title = "Twist (thick), gain x true displacement (thin): " + e.servo.law;
  plot.x_label = "time [s]";
  plot.y_label = "axis (each scaled to its largest true value)";
  plot.x_min = e.time.front();
  plot.x_max = std::max(e.time.back(), plot.x_min + 1e-3);
  plot.y_min = -0.8;
  plot.y_max = 11.0 + 0.8;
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
    j["law"] = e.servo.law;
    j["interaction"] = e.servo.interaction;
    j["depth"] = e.servo.depth;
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
    out.push_back(j);
  }
  return out;
}

}  // namespace markerservo
