#include "markerservo/features/point_features.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <vector>

namespace markerservo {

int PointFeatures::count() const {
  int n = 0;
  for (bool v : valid) n += v ? 1 : 0;
  return n;
}

double depth_from_size(double size_px, const CameraModel& camera, const BoardModel& board) {
  if (!(size_px > 0) || !std::isfinite(size_px)) return 0;
  return std::sqrt(camera.fx * camera.fy) * board.outer_size / size_px;
}

Eigen::Vector2d normalise_pixel(const Eigen::Vector2d& uv, const CameraModel& camera) {
  if (camera.is_pinhole()) {
    return {(uv.x() - camera.cx) / camera.fx, (uv.y() - camera.cy) / camera.fy};
  }
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  std::vector<cv::Point2d> in{{uv.x(), uv.y()}}, out;
  cv::undistortPoints(in, out, K, camera.distortion);
  return {out[0].x, out[0].y};
}

PointFeatures make_features(const Detection& detection, const CameraModel& camera,
                            const BoardModel& board, DepthMode mode, double constant_depth) {
  PointFeatures f;
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    const MarkerObservation& m = detection.markers[i];
    if (m.status != MarkerStatus::found || !m.uv.allFinite()) continue;
    const double Z =
        mode == DepthMode::constant ? constant_depth : depth_from_size(m.size_px, camera, board);
    if (!(Z > 0) || !std::isfinite(Z)) continue;
    f.valid[i] = true;
    f.s[i] = normalise_pixel(m.uv, camera);
    f.Z[i] = Z;
    sum += Z;
  }
  if (mode == DepthMode::measured && f.count() > 0) {
    const double Z = sum / f.count();
    for (int i = 0; i < 4; ++i) {
      if (f.valid[i]) f.Z[i] = Z;
    }
  }
  return f;
}

bool board_centre_weights(const BoardModel& board, const std::array<bool, 4>& use,
                          std::array<double, 4>& w) {
  // Rows: sum w = 1, sum w m_x = 0, sum w m_y = 0; the smallest-norm solution.
  Eigen::Matrix<double, 3, Eigen::Dynamic> A(3, 4);
  int n = 0;
  std::array<int, 4> ids{};
  for (int i = 0; i < 4; ++i) {
    if (!use[i]) continue;
    A.col(n) << 1.0, board.markers[i].position.x(), board.markers[i].position.y();
    ids[n++] = i;
  }
  if (n < 3) return false;
  const Eigen::MatrixXd An = A.leftCols(n);
  const Eigen::Matrix3d AAt = An * An.transpose();
  // Three markers on a line (or nearly): the centre is not their affine combination.
  if (std::abs(AAt.determinant()) < 1e-12 * std::pow(AAt.trace(), 3)) return false;
  const Eigen::VectorXd x = An.transpose() * AAt.ldlt().solve(Eigen::Vector3d(1, 0, 0));
  w.fill(0);
  for (int k = 0; k < n; ++k) w[ids[k]] = x[k];
  return true;
}

bool board_centre(const PointFeatures& f, const BoardModel& board, Eigen::Vector3d& centre) {
  std::array<double, 4> w{};
  if (!board_centre_weights(board, f.valid, w)) return false;
  centre.setZero();
  for (int i = 0; i < 4; ++i) {
    if (f.valid[i]) centre += w[i] * f.Z[i] * Eigen::Vector3d(f.s[i].x(), f.s[i].y(), 1.0);
  }
  return true;
}

}  // namespace markerservo
