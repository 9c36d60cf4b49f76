#include "markerservo/robot/sim_arm.hpp"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

/// J3, the elbow, and J5, the wrist bend (J4 and J6 are aligned at J5 = 0).
constexpr std::size_t kElbow = 2;
constexpr std::size_t kWrist = 4;

/// -1 or +1: the side of a singularity at q = boundary; 0 on it.
int side_of(double q, double boundary = 0) { return q > boundary ? 1 : (q < boundary ? -1 : 0); }

/// J3 of the stretched elbow, the wrist centre farthest from the J2 axis: the elbow
/// singularity of an arm shaped like the RV-6S (J3's a along the forearm's start, J4's d along
/// it), -72.4 deg on the RV-6S.
double stretched_elbow(const ArmKinematics& k) {
  return -std::atan2(k.joints()[3].d, k.joints()[2].a);
}

void check_q(const ArmKinematics& k, const Vector6d& q) {
  if (!q.allFinite() || !k.within_limits(q)) {
    const Eigen::IOFormat f(Eigen::StreamPrecision, Eigen::DontAlignCols, ", ", ", ", "", "", "[",
                            "]");
    std::ostringstream os;
    os << (q * 180.0 / std::numbers::pi).transpose().format(f);
    throw Error(fmt::format("q = {} deg: must be finite and within the joint limits", os.str()));
  }
}

}  // namespace

DampedSolution damped_least_squares(const Matrix6d& J, const Vector6d& twist,
                                    const ResolvedRateOptions& options) {
  const Eigen::JacobiSVD<Matrix6d> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector6d sigma = svd.singularValues();  // descending
  DampedSolution s;
  s.sigma_min = sigma[5];
  const double ratio = s.sigma_min / options.singular_threshold;
  const double lambda2 =
      ratio < 1 ? options.damping_max * options.damping_max * (1 - ratio * ratio) : 0.0;
  s.damping = std::sqrt(lambda2);
  const Vector6d ut_twist = svd.matrixU().transpose() * twist;
  Vector6d gain;
  for (Eigen::Index i = 0; i < 6; ++i) {
    const double d = sigma[i] * sigma[i] + lambda2;
    gain[i] = d > 0 ? sigma[i] / d : 0.0;
  }
  s.q_dot = svd.matrixV() * gain.cwiseProduct(ut_twist);
  return s;
}

SimArm::SimArm(ArmKinematics kinematics, const Vector6d& q_home, const ResolvedRateOptions& options,
               const Eigen::Isometry3d& T_flange_camera)
    : kinematics_(std::move(kinematics)),
      options_(options),
      T_flange_camera_(T_flange_camera),
      q_(q_home),
      q3_stretched_(stretched_elbow(kinematics_)),
      elbow_side_(side_of(q_home[kElbow], q3_stretched_)),
      wrist_side_(side_of(q_home[kWrist])) {
  auto positive = [](const char* key, double v) {
    if (!std::isfinite(v) || v <= 0) {
      throw Error(fmt::format("{} = {}: must be a finite number > 0", key, v));
    }
  };
  positive("singular_threshold", options.singular_threshold);
  positive("damping_max", options.damping_max);
  positive("max_substep_s", options.max_substep_s);
  check_q(kinematics_, q_);
}

Vector6d SimArm::rv6s_home() {
  constexpr double deg = std::numbers::pi / 180.0;
  Vector6d q;
  q << 0, 0, 45 * deg, 0, 45 * deg, 0;
  return q;
}

Vector6d SimArm::joints_from_degrees(const std::array<double, 6>& degrees) {
  Vector6d q;
  for (int i = 0; i < 6; ++i)
    q[i] = degrees[static_cast<std::size_t>(i)] * std::numbers::pi / 180.0;
  return q;
}

void SimArm::set_q(const Vector6d& q) {
  check_q(kinematics_, q);
  q_ = q;
  q_dot_.setZero();
  elbow_side_ = side_of(q[kElbow], q3_stretched_);
  wrist_side_ = side_of(q[kWrist]);
}

Eigen::Isometry3d SimArm::tool_pose() const { return kinematics_.T_base_tool(q_); }

Eigen::Isometry3d SimArm::camera_pose() const {
  return kinematics_.T_base_flange(q_) * T_flange_camera_;
}

ArmStep SimArm::step(const Vector6d& twist_base, double dt) {
  if (!twist_base.allFinite() || !std::isfinite(dt) || dt < 0 || dt > 60) {
    throw Error(
        fmt::format("SimArm::step: dt = {} s: must be in [0, 60], with a finite twist", dt));
  }
  ArmStep result;
  result.sigma_min = std::numeric_limits<double>::infinity();
  q_dot_.setZero();
  const auto n = static_cast<int>(std::ceil(dt / options_.max_substep_s - 1e-9));
  const double h = n > 0 ? dt / n : 0.0;
  const auto& joints = kinematics_.joints();
  // Position limits, with J3 and J5 kept on their sides of the elbow and wrist singularities
  // while the configuration is kept: no mechanical limit, but the configuration flags a
  // robot controller keeps in a Cartesian motion.
  const bool keep = options_.keep_configuration;
  const auto q_min = [&](std::size_t i) {
    if (keep && i == kElbow && elbow_side_ > 0) return std::max(q3_stretched_, joints[i].q_min);
    if (keep && i == kWrist && wrist_side_ > 0) return 0.0;
    return joints[i].q_min;
  };
  const auto q_max = [&](std::size_t i) {
    if (keep && i == kElbow && elbow_side_ < 0) return std::min(q3_stretched_, joints[i].q_max);
    if (keep && i == kWrist && wrist_side_ < 0) return 0.0;
    return joints[i].q_max;
  };
  // The factor that brings every joint within its speed limit, with the joint that sets it.
  auto speed_scale = [&joints](const Vector6d& q_dot, int& limiting) {
    double scale = 1;
    for (std::size_t i = 0; i < 6; ++i) {
      const double v = std::abs(q_dot[static_cast<Eigen::Index>(i)]);
      if (v * scale > joints[i].q_dot_max) {
        scale = joints[i].q_dot_max / v;
        limiting = static_cast<int>(i);
      }
    }
    return scale;
  };
  for (int k = 0; k < n; ++k) {
    // Midpoint rule: q_dot from J at the middle of the substep, second-order accurate, so a
    // constant twist is followed to micrometres over seconds.
    int limiting = -1;
    const DampedSolution s0 = damped_least_squares(kinematics_.jacobian(q_), twist_base, options_);
    const Vector6d q_mid = q_ + 0.5 * h * speed_scale(s0.q_dot, limiting) * s0.q_dot;
    const DampedSolution s =
        damped_least_squares(kinematics_.jacobian(q_mid), twist_base, options_);
    result.sigma_min = std::min(result.sigma_min, s.sigma_min);
    result.damping = std::max(result.damping, s.damping);
    // One factor for the whole vector keeps the direction of motion.
    limiting = -1;
    double scale = speed_scale(s.q_dot, limiting);
    bool at_limit = false;
    for (std::size_t i = 0; i < 6; ++i) {
      const auto e = static_cast<Eigen::Index>(i);
      const double travel = s.q_dot[e] * scale * h;
      const double room = travel > 0 ? q_max(i) - q_[e] : q_[e] - q_min(i);
      if (std::abs(travel) > room) {
        scale *= std::max(room, 0.0) / std::abs(travel);
        limiting = static_cast<int>(i);
        at_limit = true;
      }
    }
    q_dot_ = s.q_dot * scale;
    for (std::size_t i = 0; i < 6; ++i) {
      const auto e = static_cast<Eigen::Index>(i);
      // Rounding must not carry a joint past its limit.
      q_[e] = std::clamp(q_[e] + q_dot_[e] * h, q_min(i), q_max(i));
    }
    // On a singularity the configuration is the side the arm leaves it to.
    if (elbow_side_ == 0) elbow_side_ = side_of(q_[kElbow], q3_stretched_);
    if (wrist_side_ == 0) wrist_side_ = side_of(q_[kWrist]);
    if (scale < result.scale) {
      result.scale = scale;
      result.limiting_joint = limiting;
    }
    result.at_joint_limit = result.at_joint_limit || at_limit;
  }
  if (n == 0) {
    result.sigma_min =
        damped_least_squares(kinematics_.jacobian(q_), Vector6d::Zero(), options_).sigma_min;
  }
  return result;
}

}  // namespace markerservo
