#include "markerservo/shaping/twist_shaping.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

#include "markerservo/core/error.hpp"

namespace markerservo {

Vector6d apply_dead_zone(const Vector6d& displacement, double linear, double angular) {
  Vector6d out;
  for (int k = 0; k < 6; ++k) {
    const double zone = k < 3 ? linear : angular;
    const double a = std::abs(displacement[k]) - zone;
    out[k] = a > 0 ? std::copysign(a, displacement[k]) : 0.0;
  }
  return out;
}

Vector6d shape_twist(const Vector6d& displacement, const ServoSettings& servo,
                     const LimitsSettings& limits) {
  return gain_twist(apply_dead_zone(displacement, servo.dead_zone_linear, servo.dead_zone_angular),
                    servo, limits);
}

DeadZone::DeadZone(const ServoSettings& servo) : servo_(servo) {}

Vector6d DeadZone::apply(const Vector6d& displacement, const Vector6d& sigma) {
  Vector6d out = Vector6d::Zero();
  for (int k = 0; k < 6; ++k) {
    const double floor = k < 3 ? servo_.dead_zone_linear : servo_.dead_zone_angular;
    const double s = std::isfinite(sigma[k]) ? std::max(0.0, sigma[k]) : 0.0;
    // The still hand's motion (the zone) and the frame's noise add in quadrature.
    const double start = std::hypot(floor, servo_.start_sigmas * s);
    const double stop = std::max(0.0, start - (servo_.start_sigmas - servo_.stop_sigmas) * s);
    const double a = std::abs(displacement[k]);
    bool& on = active_[static_cast<std::size_t>(k)];
    on = on ? a > stop : a > start;
    if (on) out[k] = std::copysign(a - stop, displacement[k]);
  }
  return out;
}

OneEuroFilter::OneEuroFilter(const ServoSettings& servo) : servo_(servo) {}

Vector6d OneEuroFilter::apply(const Vector6d& x, Vector6d& sigma) {
  if (!enabled()) return x;
  if (!primed_) {
    primed_ = true;
    x_ = x;
    dx_.setZero();
    return x;
  }
  const double te = 1.0 / servo_.frame_rate_hz;
  // Step factor of a first-order low-pass with cut-off fc sampled every te.
  const auto alpha = [te](double fc) {
    return 1.0 / (1.0 + 1.0 / (2 * std::numbers::pi * fc * te));
  };
  const double a_d = alpha(servo_.smooth_d_cutoff_hz);
  for (int k = 0; k < 6; ++k) {
    const double zone = k < 3 ? servo_.dead_zone_linear : servo_.dead_zone_angular;
    dx_[k] = a_d * (x[k] - x_[k]) / te + (1 - a_d) * dx_[k];
    const double fc =
        servo_.smooth_min_cutoff_hz + servo_.smooth_beta * std::abs(dx_[k]) / std::max(zone, 1e-9);
    const double a = alpha(fc);
    x_[k] = a * x[k] + (1 - a) * x_[k];
    sigma[k] *= std::sqrt(a / (2 - a));
  }
  return x_;
}

Vector6d gain_twist(const Vector6d& d, const ServoSettings& servo, const LimitsSettings& limits) {
  Vector6d twist;
  for (int k = 0; k < 6; ++k) {
    twist[k] = (k < 3 ? servo.gain_linear : servo.gain_angular) * servo.sensitivity[k] * d[k];
  }
  if (servo.normalise) {
    const double v = twist.head<3>().norm(), w = twist.tail<3>().norm();
    if (v > 0) twist.head<3>() *= limits.linear_speed / v;
    if (w > 0) twist.tail<3>() *= limits.angular_speed / w;
  }
  return twist;
}

namespace {

int axis_index(const std::string& bare) {
  static const char* names[] = {"x", "y", "z", "rx", "ry", "rz"};
  for (int k = 0; k < 6; ++k) {
    if (bare == names[k]) return k;
  }
  throw Error("axes.map entry " + bare + ": must be one of x, y, z, rx, ry, rz");
}

}  // namespace

Vector6d map_axes(const AxesSettings& axes, const Vector6d& twist_camera) {
  Vector6d out;
  for (int i = 0; i < 6; ++i) {
    const std::string& a = axes.map[i];
    const bool negative = !a.empty() && a[0] == '-';
    const int k = axis_index(negative || (!a.empty() && a[0] == '+') ? a.substr(1) : a);
    out[i] = negative ? -twist_camera[k] : twist_camera[k];
  }
  return out;
}

AxesSettings axes_from_rotation(const Eigen::Matrix3d& R, double tolerance) {
  static const char* names[] = {"x", "y", "z"};
  AxesSettings axes;
  bool ok = std::abs(R.determinant() - 1) < 3 * tolerance;
  for (int i = 0; i < 3 && ok; ++i) {
    // Base axis i takes the one camera axis k with R(i, k) = +-1.
    Eigen::Index k = 0;
    const double a = R.row(i).cwiseAbs().maxCoeff(&k);
    ok = std::abs(a - 1) < tolerance && R.row(i).cwiseAbs().sum() - a < tolerance;
    const std::string sign = R(i, k) < 0 ? "-" : "";
    axes.map[static_cast<std::size_t>(i)] = sign + names[k];
    axes.map[static_cast<std::size_t>(i + 3)] = sign + "r" + names[k];
  }
  if (!ok) {
    std::ostringstream os;
    os << R.format(Eigen::IOFormat(6, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]"));
    throw Error(fmt::format(
        "R_base_camera = {}: the camera's axes must be the base axes up to order and sign "
        "(a signed permutation, det +1) for an axis map",
        os.str()));
  }
  return axes;
}

}  // namespace markerservo
