#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

namespace markerservo {

/// A pinhole camera with optional Brown-Conrady distortion, in OpenCV's conventions:
/// pixels with u right and v down, origin at the centre of the top-left pixel; the camera
/// frame has x right, y down and z along the optical axis, in metres.
struct CameraModel {
  int width = 640;                     ///< image width [px]
  int height = 480;                    ///< image height [px]
  double fx = 554.26;                  ///< focal length along u [px]
  double fy = 554.26;                  ///< focal length along v [px]
  double cx = 319.5;                   ///< principal point u [px]
  double cy = 239.5;                   ///< principal point v [px]
  std::array<double, 5> distortion{};  ///< k1, k2, p1, p2, k3 (OpenCV order) [-]

  /// A distortion-free camera of the given size and horizontal field of view [deg],
  /// with square pixels and the principal point at the image centre.
  static CameraModel from_fov(int width, int height, double hfov_deg);

  /// Projects a point in the camera frame [m] to pixels (eq. 4.6, plus distortion).
  /// Precondition: p.z() > 0.
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p) const;

  /// True when the model has no distortion terms.
  [[nodiscard]] bool is_pinhole() const;

  /// The same camera for frames of `width` x `height` [px] with the same aspect ratio (the
  /// sensor read out at another resolution): focal lengths and principal point scaled, the
  /// pixel centres kept, the distortion unchanged (it acts on normalised coordinates). None
  /// when the aspect differs by more than half a pixel: the image was cropped or padded, and
  /// no scaling gives its intrinsics.
  [[nodiscard]] std::optional<CameraModel> scaled_to(int width, int height) const;

  /// Horizontal field of view [deg].
  [[nodiscard]] double hfov_deg() const;

  bool operator==(const CameraModel&) const = default;
};

}  // namespace markerservo
