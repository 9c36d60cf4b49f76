#include "markerservo/kinematics/arm_kinematics.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d dh_transform(const DhJoint& j, double q) {
  const double theta = q + j.theta_offset;
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(j.alpha), sa = std::sin(j.alpha);
  Eigen::Matrix4d m;
  m << ct, -st * ca, st * sa, j.a * ct,  //
      st, ct * ca, -ct * sa, j.a * st,   //
      0, sa, ca, j.d,                    //
      0, 0, 0, 1;
  Eigen::Isometry3d T;
  T.matrix() = m;
  return T;
}

}  // namespace

ArmKinematics::ArmKinematics(const std::array<DhJoint, 6>& joints,
                             const Eigen::Isometry3d& T_flange_tool)
    : joints_(joints), T_flange_tool_(T_flange_tool) {
  for (std::size_t i = 0; i < 6; ++i) {
    const DhJoint& j = joints_[i];
    if (!(j.q_min < j.q_max)) {
      throw Error(fmt::format("joint {} limits = [{}, {}]: q_min must be below q_max", i + 1,
                              j.q_min, j.q_max));
    }
    if (!(j.q_dot_max > 0) || !std::isfinite(j.q_dot_max)) {
      throw Error(
          fmt::format("joint {} q_dot_max = {}: must be a finite number > 0", i + 1, j.q_dot_max));
    }
  }
}

ArmKinematics ArmKinematics::rv6s(const Eigen::Isometry3d& T_flange_tool) {
  const double h = std::numbers::pi / 2;
  // d, a, alpha, theta offset, limits, speed (reference/melfa-mxt.md, "RV-6S kinematics").
  return ArmKinematics({{
                           {0.350, 0.085, -h, 0, -170 * kDeg, 170 * kDeg, 401 * kDeg},
                           {0.0, 0.280, 0, -h, -92 * kDeg, 135 * kDeg, 321 * kDeg},
                           {0.0, 0.100, -h, 0, -107 * kDeg, 166 * kDeg, 401 * kDeg},
                           {0.315, 0.0, h, 0, -160 * kDeg, 160 * kDeg, 352 * kDeg},
                           {0.0, 0.0, -h, 0, -120 * kDeg, 120 * kDeg, 450 * kDeg},
                           {0.085, 0.0, 0, 0, -360 * kDeg, 360 * kDeg, 660 * kDeg},
                       }},
                       T_flange_tool);
}

Eigen::Isometry3d ArmKinematics::T_base_flange(const Vector6d& q) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 6; ++i)
    T = T * dh_transform(joints_[i], q[static_cast<Eigen::Index>(i)]);
  return T;
}

Eigen::Isometry3d ArmKinematics::T_base_tool(const Vector6d& q) const {
  return T_base_flange(q) * T_flange_tool_;
}

Matrix6d ArmKinematics::jacobian(const Vector6d& q) const {
  // Column i: joint i turns about z_(i-1) through o_(i-1), so the TCP moves with
  // z_(i-1) x (p - o_(i-1)) and turns with z_(i-1).
  std::array<Eigen::Vector3d, 6> z, o;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 6; ++i) {
    z[i] = T.linear().col(2);
    o[i] = T.translation();
    T = T * dh_transform(joints_[i], q[static_cast<Eigen::Index>(i)]);
  }
  const Eigen::Vector3d p = (T * T_flange_tool_).translation();
  Matrix6d J;
  for (std::size_t i = 0; i < 6; ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    J.block<3, 1>(0, c) = z[i].cross(p - o[i]);
    J.block<3, 1>(3, c) = z[i];
  }
  return J;
}

bool ArmKinematics::within_limits(const Vector6d& q) const {
  for (std::size_t i = 0; i < 6; ++i) {
    const double qi = q[static_cast<Eigen::Index>(i)];
    if (!(qi >= joints_[i].q_min && qi <= joints_[i].q_max)) return false;
  }
  return true;
}

double ArmKinematics::reach() const {
  // Group the DH chain into vectors rigid in one frame each: a_i x_i + d_(i+1) z_i lies in
  // frame i (x_i and z_i are perpendicular), and the last one, a_6 x_6 plus the tool offset,
  // in frame 6. From the shoulder (frame 1's origin moved by d2 z1) to the TCP that is frames
  // 2 to 6; the triangle inequality bounds their sum by the sum of their lengths.
  double r = 0;
  for (std::size_t i = 1; i < 5; ++i) r += std::hypot(joints_[i].a, joints_[i + 1].d);
  r += (Eigen::Vector3d(joints_[5].a, 0, 0) + T_flange_tool_.translation()).norm();
  return r;
}

double ArmKinematics::shoulder_height() const {
  return joints_[0].d + joints_[1].d * std::cos(joints_[0].alpha);
}

double ArmKinematics::shoulder_radius() const {
  return std::hypot(joints_[0].a, joints_[1].d * std::sin(joints_[0].alpha));
}

bool ArmKinematics::within_reach(const Eigen::Vector3d& p_base_tool, double margin_m) const {
  if (!p_base_tool.allFinite()) return false;
  // The nearest point of the shoulder circle lies in the TCP's own vertical half-plane.
  const double rho = std::hypot(p_base_tool.x(), p_base_tool.y());
  const double distance = std::hypot(rho - shoulder_radius(), p_base_tool.z() - shoulder_height());
  return distance <= reach() + margin_m;
}

}  // namespace markerservo
