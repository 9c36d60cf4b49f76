#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/markers/marker_finder.hpp"

namespace markerservo {

/// Which candidate is marker A, B, C and D (-1: none), and how well they fit the board.
struct BoardMatch {
  std::array<int, 4> pick{-1, -1, -1, -1};
  int count = 0;
  double cost = 0;  ///< lower is better, among matches of the same count
};

/// Expected positions of the markers, from tracking; empty entries are unknown.
using MarkerPrior = std::array<std::optional<Eigen::Vector2d>, 4>;

/// Assigns candidates to the markers with the board model: colours say which markers a
/// candidate can be, and a set of markers must look like the board seen by a camera: the
/// same orientation (a printed board is never seen mirrored), marker sizes and shapes that
/// agree with the homography of the set, a plausible perspective. A look-alike marker, a
/// blob of the outer colour or a hand cannot satisfy all of it. Prefers more markers, then
/// the better fit, then markers that moved with the others since the last frame. Two
/// markers cannot be checked against the board: they are kept only where tracking expects
/// them, one never.
class BoardMatcher {
 public:
  explicit BoardMatcher(const BoardModel& board);

  [[nodiscard]] BoardMatch match(const std::vector<MarkerCandidate>& candidates,
                                 const MarkerPrior& prior) const;

  /// Fit cost of candidates picked for markers (-1 for none); nullopt when implausible.
  [[nodiscard]] std::optional<double> fit_cost(const std::vector<MarkerCandidate>& candidates,
                                               const std::array<int, 4>& pick) const;

 private:
  /// The turn of the picked set in the image from upright [rad, -pi..pi], from its first
  /// two markers.
  [[nodiscard]] double in_plane_angle(const std::vector<MarkerCandidate>& candidates,
                                      const std::array<int, 4>& pick) const;

  BoardModel board_;
};

/// The homography that maps the board plane (x, y) [m] to pixels, from four correspondences.
[[nodiscard]] std::optional<Eigen::Matrix3d> homography_from_4(
    const std::array<Eigen::Vector2d, 4>& board_xy, const std::array<Eigen::Vector2d, 4>& uv);

/// The affine map board plane -> pixels from three correspondences.
[[nodiscard]] std::optional<Eigen::Matrix3d> affine_from_3(
    const std::array<Eigen::Vector2d, 3>& board_xy, const std::array<Eigen::Vector2d, 3>& uv);

/// Applies a plane map to a board point.
[[nodiscard]] Eigen::Vector2d map_point(const Eigen::Matrix3d& H, const Eigen::Vector2d& xy);

/// Centroid of the image of the square of side `side` centred at `xy`, minus the image of
/// `xy`: what a centroid measures beyond the projected centre under perspective [px].
[[nodiscard]] Eigen::Vector2d perspective_bias(const Eigen::Matrix3d& H, const Eigen::Vector2d& xy,
                                               double side);

}  // namespace markerservo
