#pragma once

#include <Eigen/Core>
#include <array>

#include "markerservo/core/pose.hpp"
#include "markerservo/features/point_features.hpp"
#include "markerservo/servo/servo_settings.hpp"

namespace markerservo {

/// Interaction matrix of an image point (eq. 4.11): the rate of its normalised coordinates
/// s = (x, y) for the camera's velocity v_c = (v, w) in its own frame, s_dot = L_p v_c.
/// Precondition: Z > 0 [m].
[[nodiscard]] Eigen::Matrix<double, 2, 6> point_interaction(const Eigen::Vector2d& s, double Z);

/// Stacked interaction matrix (eq. 4.12) and error e = s - s* over the points `ids` (rows
/// 2k, 2k+1 for ids[k]), evaluated as `at` says. Precondition: every id is valid in both.
void stack_interaction(const PointFeatures& current, const PointFeatures& desired, const int* ids,
                       int n, InteractionAt at, Eigen::MatrixXd& L, Eigen::VectorXd& e);

/// Changes the reference point of a camera twist: from the camera origin to `centre` (a point
/// in the camera frame [m]), v_centre = v_origin + w x centre; w is unchanged.
[[nodiscard]] Vector6d twist_about(const Vector6d& twist_origin, const Eigen::Vector3d& centre);

}  // namespace markerservo
