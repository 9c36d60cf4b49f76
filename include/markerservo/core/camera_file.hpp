#pragma once

#include <filesystem>

#include "markerservo/core/camera.hpp"

namespace markerservo {

/// Reads a camera's intrinsics from a calibration file that another tool wrote:
/// - OpenCV's FileStorage (YAML, XML or JSON, as `calibrateCamera` samples and most tools write
///   them): `image_width`, `image_height`, `camera_matrix` and `distortion_coefficients`, each
///   matrix an `opencv-matrix` (rows, cols, dt, data);
/// - ROS's `camera_info` YAML (camera_calibration, camera_info_manager): the same keys with
///   matrices as {rows, cols, data}, and `distortion_model: plumb_bob`.
/// The distortion is OpenCV's k1, k2, p1, p2, k3; a file with 4 coefficients has k3 = 0, and
/// one with 8, 12 or 14 (the rational and thin-prism models) is taken only when the terms
/// beyond k3 are zero. Throws Error naming the file, the key and what is wrong (unreadable,
/// missing, wrong shape, not finite, skew, another distortion model).
[[nodiscard]] CameraModel read_camera_file(const std::filesystem::path& path);

}  // namespace markerservo
