#include "markerservo/synth/calibration_views.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

constexpr double kInk = 28;     // printed black [grey level]
constexpr double kPaper = 228;  // the sheet
constexpr double kWall = 120;   // behind the sheet, at the frame's centre

/// The target's points span [0, x_max] x [0, y_max] in its frame [m].
double x_max(const CalibrationTarget& t) {
  const int steps =
      t.pattern == TargetPattern::asymmetric_circles ? 2 * t.columns - 1 : t.columns - 1;
  return steps * t.spacing;
}
double y_max(const CalibrationTarget& t) { return (t.rows - 1) * t.spacing; }

/// The normalised undistorted coordinates of the pixel (u, v): OpenCV's distortion inverted
/// by fixed-point iteration (a contraction for any distortion a real lens has in the frame).
cv::Point2d undistort(const CameraModel& c, double u, double v) {
  const double xd = (u - c.cx) / c.fx;
  const double yd = (v - c.cy) / c.fy;
  const auto& [k1, k2, p1, p2, k3] = c.distortion;
  double x = xd, y = yd;
  for (int i = 0; i < 100; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    const double x_next = (xd - dx) / radial;
    const double y_next = (yd - dy) / radial;
    const bool converged = std::abs(x_next - x) + std::abs(y_next - y) < 1e-14;
    x = x_next;
    y = y_next;
    if (converged) break;
  }
  return {x, y};
}

/// What is printed on a target's sheet, for looking up a grey level.
struct Print {
  CalibrationTarget target;
  std::vector<CharucoMarker> markers;  // ChArUco's codes
  std::vector<int> square_marker;      // the code in each square, -1 for none; row by row
};

Print print_of(const CalibrationTarget& t) {
  Print p{t, charuco_markers(t), {}};
  if (p.markers.empty()) return p;
  const int w = t.columns + 1;
  p.square_marker.assign(static_cast<std::size_t>(w * (t.rows + 1)), -1);
  for (std::size_t k = 0; k < p.markers.size(); ++k) {
    const int i = static_cast<int>(std::floor(p.markers[k].centre.x / t.spacing)) + 1;
    const int j = static_cast<int>(std::floor(p.markers[k].centre.y / t.spacing)) + 1;
    p.square_marker[static_cast<std::size_t>(j * w + i)] = static_cast<int>(k);
  }
  return p;
}

/// The printed grey level at (x, y) on the target's plane [m]; negative off the sheet.
double shade(const Print& print, double x, double y) {
  const CalibrationTarget& t = print.target;
  const double s = t.spacing;
  const double margin = 1.5 * s;  // as board_print prints it
  if (x < -margin || y < -margin || x > x_max(t) + margin || y > y_max(t) + margin) return -1;
  switch (t.pattern) {
    case TargetPattern::chessboard:
    case TargetPattern::charuco: {
      // (columns + 1) x (rows + 1) squares; the inner corners are the points.
      if (x < -s || y < -s || x >= t.columns * s || y >= t.rows * s) return kPaper;
      const auto i = static_cast<long>(std::floor(x / s));
      const auto j = static_cast<long>(std::floor(y / s));
      if (black_square(i, j)) return kInk;
      if (print.markers.empty()) return kPaper;
      const int k =
          print.square_marker[static_cast<std::size_t>((j + 1) * (t.columns + 1) + i + 1)];
      if (k < 0) return kPaper;
      const CharucoMarker& m = print.markers[static_cast<std::size_t>(k)];
      // The code's cells, row 0 towards -y.
      const double a = (x - m.centre.x) / m.side + 0.5;
      const double b = (y - m.centre.y) / m.side + 0.5;
      if (a < 0 || b < 0 || a >= 1 || b >= 1) return kPaper;
      const int n = m.cells.rows;
      const int col = std::min(n - 1, static_cast<int>(a * n));
      const int row = std::min(n - 1, static_cast<int>(b * n));
      return m.cells.at<std::uint8_t>(row, col) == 0 ? kInk : kPaper;
    }
    case TargetPattern::circles: {
      const double j = std::round(x / s);
      const double i = std::round(y / s);
      if (i < 0 || j < 0 || i >= t.rows || j >= t.columns) return kPaper;
      return std::hypot(x - j * s, y - i * s) <= dot_diameter(t) / 2 ? kInk : kPaper;
    }
    case TargetPattern::asymmetric_circles: {
      const double i = std::round(y / s);
      if (i < 0 || i >= t.rows) return kPaper;
      const double odd = std::fmod(i, 2.0);
      const double j = std::round((x / s - odd) / 2);
      if (j < 0 || j >= t.columns) return kPaper;
      return std::hypot(x - (2 * j + odd) * s, y - i * s) <= dot_diameter(t) / 2 ? kInk : kPaper;
    }
  }
  return kPaper;
}

/// Whether every point of the target's sheet out to `reach` beyond its points projects into
/// the frame with `margin_px` to spare.
bool fits(const CameraModel& c, const CalibrationTarget& t, const Eigen::Isometry3d& T,
          double reach, double margin_px) {
  const int n = 8;
  for (int a = 0; a <= n; ++a) {
    for (int b = 0; b <= n; ++b) {
      if (a != 0 && a != n && b != 0 && b != n) continue;  // the outline is enough
      const double x = -reach + (x_max(t) + 2 * reach) * a / n;
      const double y = -reach + (y_max(t) + 2 * reach) * b / n;
      const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, 0);
      if (p.z() <= 0.05) return false;
      // Inside the field where the distortion still maps outward monotonically.
      const double r2 = (p.x() * p.x() + p.y() * p.y()) / (p.z() * p.z());
      if (r2 > 1.0) return false;
      const Eigen::Vector2d uv = c.project(p);
      if (uv.x() < margin_px || uv.y() < margin_px || uv.x() > c.width - 1 - margin_px ||
          uv.y() > c.height - 1 - margin_px) {
        return false;
      }
    }
  }
  return true;
}

}  // namespace

std::vector<Eigen::Isometry3d> calibration_poses(const CameraModel& camera,
                                                 const CalibrationTarget& target, int count,
                                                 std::uint64_t seed) {
  check_target(target);
  // Where the target's centre is put, in halves of the frame from its centre, in turn.
  static constexpr std::array<std::array<double, 2>, 9> kPlaces{{{0, 0},
                                                                 {-0.55, -0.55},
                                                                 {0.55, 0.55},
                                                                 {0.55, -0.55},
                                                                 {-0.55, 0.55},
                                                                 {0, -0.6},
                                                                 {0.6, 0},
                                                                 {0, 0.6},
                                                                 {-0.6, 0}}};
  // Tilts about x and y [deg]: toward and away from the camera, in turn.
  static constexpr std::array<std::array<double, 2>, 6> kTilts{
      {{30, 0}, {0, 30}, {-30, 0}, {0, -30}, {22, 22}, {-22, 22}}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  const double deg = std::numbers::pi / 180;
  const double width_m = x_max(target);
  const double height_m = y_max(target);
  const Eigen::Vector3d centre(width_m / 2, height_m / 2, 0);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < count; ++k) {
    const auto& place = kPlaces[static_cast<std::size_t>(k) % kPlaces.size()];
    const auto& tilt = kTilts[static_cast<std::size_t>(k) % kTilts.size()];
    const Eigen::Matrix3d R =
        (Eigen::AngleAxisd((tilt[0] + 5 * jitter(rng)) * deg, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd((tilt[1] + 5 * jitter(rng)) * deg, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(12 * jitter(rng) * deg, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    const double fill = 0.42 + 0.06 * jitter(rng);  // of the frame's width or height
    double z = std::max(camera.fx * width_m / (fill * camera.width),
                        camera.fy * height_m / (fill * camera.height));
    double shrink = 1.0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int attempt = 0; attempt < 60; ++attempt) {
      const double u = camera.cx + place[0] * shrink * camera.width / 2;
      const double v = camera.cy + place[1] * shrink * camera.height / 2;
      const Eigen::Vector3d at((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
      T.linear() = R;
      T.translation() = at - R * centre;
      if (fits(camera, target, T, 1.5 * target.spacing, 4.0)) break;
      // Toward the centre first, then further away.
      if (shrink > 0.35) {
        shrink *= 0.9;
      } else {
        z *= 1.05;
      }
    }
    poses.push_back(T);
  }
  return poses;
}

CalibrationViewRenderer::CalibrationViewRenderer(const CameraModel& camera,
                                                 const CalibrationTarget& target,
                                                 const CalibrationRenderOptions& options)
    : camera_(camera), target_(target), options_(options) {
  check_target(target_);
  if (options_.supersample < 1 || options_.supersample > 8) {
    throw Error(
        fmt::format("supersample = {}: must be an integer in [1, 8]", options_.supersample));
  }
  if (!(options_.noise_grey >= 0 && options_.noise_grey <= 100)) {
    throw Error(
        fmt::format("noise_grey = {:g}: must be a number in [0, 100]", options_.noise_grey));
  }
  if (!(options_.blur_px >= 0 && options_.blur_px <= 50)) {
    throw Error(fmt::format("blur_px = {:g}: must be a number in [0, 50]", options_.blur_px));
  }
  // The pixels' corners, (u - 0.5, v - 0.5) for u in 0..width, v in 0..height: a subsample's
  // ray is interpolated between them (the inverse distortion is smooth: the error is below
  // 1e-4 px).
  rays_.reserve(static_cast<std::size_t>(camera_.width + 1) *
                static_cast<std::size_t>(camera_.height + 1));
  for (int v = 0; v <= camera_.height; ++v) {
    for (int u = 0; u <= camera_.width; ++u) rays_.push_back(undistort(camera_, u - 0.5, v - 0.5));
  }
}

cv::Mat CalibrationViewRenderer::render(const Eigen::Isometry3d& T_camera_target,
                                        std::uint64_t seed) const {
  const Eigen::Matrix3d Rt = T_camera_target.linear().transpose();
  const Eigen::Vector3d o = Rt * T_camera_target.translation();  // R^T t
  const Print print = print_of(target_);
  const int s = options_.supersample;
  const int s2 = s * s;
  const auto stride = static_cast<std::size_t>(camera_.width + 1);
  cv::Mat grey(camera_.height, camera_.width, CV_32F);
  for (int v = 0; v < camera_.height; ++v) {
    auto* row = grey.ptr<float>(v);
    // The wall darkens a little toward the top and the left: no flat field to lean on.
    const double wall_v = kWall + 20.0 * (v - camera_.cy) / camera_.height;
    for (int u = 0; u < camera_.width; ++u) {
      const std::size_t at = static_cast<std::size_t>(v) * stride + static_cast<std::size_t>(u);
      const cv::Point2d& c00 = rays_[at];
      const cv::Point2d& c10 = rays_[at + 1];
      const cv::Point2d& c01 = rays_[at + stride];
      const cv::Point2d& c11 = rays_[at + stride + 1];
      double sum = 0;
      for (int k = 0; k < s2; ++k) {
        // Subsamples spread evenly over the pixel.
        const double fa = (k % s + 0.5) / s;
        const double fb = (k / s + 0.5) / s;
        const cv::Point2d ray =
            (1 - fb) * ((1 - fa) * c00 + fa * c10) + fb * ((1 - fa) * c01 + fa * c11);
        const Eigen::Vector3d d = Rt * Eigen::Vector3d(ray.x, ray.y, 1.0);
        double value = -1;
        // The ray meets the target's plane z = 0 at lambda, in front of the camera.
        if (std::abs(d.z()) > 1e-12) {
          const double lambda = o.z() / d.z();
          if (lambda > 0) value = shade(print, lambda * d.x() - o.x(), lambda * d.y() - o.y());
        }
        sum += value < 0 ? wall_v + 15.0 * (u - camera_.cx) / camera_.width : value;
      }
      row[u] = static_cast<float>(sum / s2);
    }
  }
  if (options_.blur_px > 0) cv::GaussianBlur(grey, grey, {0, 0}, options_.blur_px);
  if (options_.noise_grey > 0) {
    cv::Mat noise(grey.size(), CV_32F);
    cv::RNG rng(seed * 2654435761ULL + 1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_grey);
    grey += noise;
  }
  cv::Mat eight, bgr;
  grey.convertTo(eight, CV_8U);  // rounds and saturates
  cv::cvtColor(eight, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

std::vector<std::filesystem::path> write_calibration_views(
    const CameraModel& camera, const CalibrationTarget& target, int count,
    const std::filesystem::path& folder, std::uint64_t seed,
    const CalibrationRenderOptions& options) {
  if (count < 1 || count > 1000) {
    throw Error(fmt::format("count = {}: must be an integer in [1, 1000]", count));
  }
  const CalibrationViewRenderer renderer(camera, target, options);
  const std::vector<Eigen::Isometry3d> poses = calibration_poses(camera, target, count, seed);
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) {
    throw Failure(fmt::format("{}: cannot create this folder ({})", folder.string(), ec.message()));
  }
  std::vector<std::filesystem::path> files;
  for (int k = 0; k < count; ++k) {
    const std::filesystem::path file = folder / fmt::format("view_{:03d}.png", k);
    const cv::Mat image = renderer.render(poses[static_cast<std::size_t>(k)], seed + k);
    bool written = false;
    try {
      written = cv::imwrite(file.string(), image);
    } catch (const cv::Exception&) {
      written = false;
    }
    if (!written) throw Failure(fmt::format("{}: cannot write this file", file.string()));
    files.push_back(file);
  }
  return files;
}

}  // namespace markerservo
