#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "markerservo/core/aruco_dictionary.hpp"
#include "markerservo/core/camera.hpp"
#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// The printed target of an intrinsic calibration.
enum class TargetPattern {
  chessboard,          ///< black and white squares; its points are the inner corners
  circles,             ///< a symmetric grid of black dots; its points are the dots' centres
  asymmetric_circles,  ///< OpenCV's asymmetric grid: every other row shifted by half a pitch
  charuco,             ///< a chessboard with an ArUco code in each white square: found in part too
};

constexpr std::array<EnumName<TargetPattern>, 4> enum_names(TargetPattern) {
  return {{{TargetPattern::chessboard, "chessboard"},
           {TargetPattern::circles, "circles"},
           {TargetPattern::asymmetric_circles, "asymmetric_circles"},
           {TargetPattern::charuco, "charuco"}}};
}
static_assert(enum_names_valid<TargetPattern>());

/// A calibration target: its pattern, how many points it has and how far apart they are.
/// In the target's frame the first point is the origin, x runs along a row (columns), y down
/// the rows, z = 0 on the target, metres; a point's place is target_points().
///
/// A ChArUco target is OpenCV's CharucoBoard of (columns + 1) x (rows + 1) squares, the
/// top-left one black, with the codes 0, 1, 2 ... of `dictionary` in its white squares row
/// by row; its points are the inner corners, numbered as OpenCV numbers them (row by row),
/// and a view may show only some of them.
struct CalibrationTarget {
  TargetPattern pattern = TargetPattern::chessboard;
  int rows = 6;               ///< points down the target: inner corners or dots, 2..50 [-]
  int columns = 9;            ///< points along a row, 2..50 [-]
  double spacing = 0.018;     ///< square side or dot pitch [m]; asymmetric: half the row pitch
  double marker_ratio = 0.7;  ///< ChArUco: a code's side over the square's, 0.3..0.9 [-]
  ArucoDictionary dictionary = ArucoDictionary::d4x4_50;  ///< ChArUco: the codes

  bool operator==(const CalibrationTarget&) const = default;
};

/// Throws Error naming the key ("rows = 1: must be an integer in [2, 50]") for a target that
/// cannot be found or printed: too few or too many points, a spacing outside
/// [0.001, 1] m; for ChArUco a marker_ratio outside [0.3, 0.9], a dictionary with fewer codes
/// than white squares, or an odd number of rows (an even number of lines of squares, which
/// OpenCV 4.6 lays out unlike its earlier versions and other tools).
void check_target(const CalibrationTarget& target);

/// One ArUco code of a ChArUco target, in the target's frame.
struct CharucoMarker {
  int id = 0;          ///< its code in the target's dictionary
  cv::Point2d centre;  ///< the centre of its square [m]
  double side = 0;     ///< its side, border included [m]
  cv::Mat cells;       ///< marker_cells(): row 0 towards -y, column 0 towards -x
};

/// The codes of a ChArUco target, in the order of their ids; empty for other patterns.
/// Precondition: check_target(target) passes.
[[nodiscard]] std::vector<CharucoMarker> charuco_markers(const CalibrationTarget& target);

/// Whether the target's square (i, j) is black, i along a row and j down the rows, the square
/// whose top-left corner is point (i, j); i and j from -1 (the outer squares). For a
/// chessboard and a ChArUco target.
[[nodiscard]] constexpr bool black_square(long i, long j) { return (i + j) % 2 == 0; }

/// The printed dots' diameter [m]: 0.6 spacings on a symmetric grid, 0.7 on an asymmetric one
/// (whose nearest dots are 1.41 spacings apart); 0 for a chessboard and ChArUco.
[[nodiscard]] double dot_diameter(const CalibrationTarget& target);

/// The target's points in its own frame [m]; a point's number (TargetImage::ids) is its
/// place here.
[[nodiscard]] std::vector<cv::Point3f> target_points(const CalibrationTarget& target);

/// The target's points found in an image.
struct TargetImage {
  std::vector<cv::Point2f> points;  ///< [px]
  std::vector<int> ids;             ///< each point's number in target_points(), ascending
};

/// The fewest ChArUco corners a view must show to be found: a quarter of them, at least 6.
[[nodiscard]] int min_charuco_points(const CalibrationTarget& target);

/// The image points of the target in `image` (BGR or grey, 8-bit), refined to sub-pixel for
/// a chessboard and ChArUco; nullopt when the target is not found (or the image is smaller
/// than 16 x 16 px). Chessboards and grids are found whole, every point in order; a ChArUco
/// target with at least min_charuco_points() corners that do not lie on one line.
/// Precondition: check_target(target) passes.
[[nodiscard]] std::optional<TargetImage> find_target(const cv::Mat& image,
                                                     const CalibrationTarget& target);

/// How blurred the target is in `grey` (8-bit, one channel) around its image points [px]:
/// the target's contrast (95th minus 5th percentile of the grey levels inside the points'
/// hull) over its steepest gradient in the least sharp of four directions (99th percentile),
/// the width a step edge spreads over. About 1 to 2 px for a sharp view (2.5 sigma for a
/// Gaussian blur of sigma px); 0 when the hull is empty or has no contrast.
[[nodiscard]] double edge_width_px(const cv::Mat& grey, const std::vector<cv::Point2f>& points);

/// Mean distance between two views' points [px], the better of both orders (a target that
/// looks the same turned half way round is found with its points reversed). Infinite when
/// they have not the same number of points.
[[nodiscard]] double view_shift_px(const std::vector<cv::Point2f>& a,
                                   const std::vector<cv::Point2f>& b);

/// The same for views that may show different points (ChArUco): the mean distance over the
/// points both show; infinite when they share fewer than 4 (the view is new).
[[nodiscard]] double view_shift_px(const TargetImage& a, const TargetImage& b);

/// When a view is taken and when a calibration is accepted.
struct CameraCalibrationOptions {
  double max_edge_width_px = 5.0;  ///< a view whose edge_width_px is above this is blurred [px]
  double min_shift_px =
      8.0;  ///< a view that moved less than this from a taken one is a duplicate [px]
  double max_rms_px = 1.0;   ///< the calibration is refused above this reprojection RMS [px]
  int min_views = 3;         ///< the calibration is refused with fewer views [-]
  bool estimate_k3 = false;  ///< estimate k3 too (else it stays 0: steadier with few views)
};

/// Throws Error naming the key ("max_rms_px = 0: must be a number > 0") for options out of
/// range: widths and the RMS > 0, the shift >= 0, min_views >= 3.
void check_calibration_options(const CameraCalibrationOptions& options);

/// What became of one image given to a CameraCalibrator.
enum class ViewStatus {
  taken,      ///< the target was found, sharp and new: used in the calibration
  not_found,  ///< the target is not in the image (whole, or for ChArUco enough of it)
  blurred,    ///< edge width above max_edge_width_px
  duplicate,  ///< moved less than min_shift_px from a taken view
  wrong_size  ///< another image size than the first view's with the target found
};

constexpr std::array<EnumName<ViewStatus>, 5> enum_names(ViewStatus) {
  return {{{ViewStatus::taken, "taken"},
           {ViewStatus::not_found, "not_found"},
           {ViewStatus::blurred, "blurred"},
           {ViewStatus::duplicate, "duplicate"},
           {ViewStatus::wrong_size, "wrong_size"}}};
}
static_assert(enum_names_valid<ViewStatus>());

/// One image given to a CameraCalibrator and what became of it.
struct CalibrationView {
  int index = 0;  ///< its place among the images given, from 0
  cv::Size size;  ///< the image's size [px]
  ViewStatus status = ViewStatus::not_found;
  TargetImage found;         ///< the target's image points when found [px]
  double edge_width_px = 0;  ///< when found [px]
  double shift_px = 0;       ///< when found: to the nearest taken view (0 for the first) [px]
  int nearest = -1;          ///< when found: index of that view, -1 for none
};

/// An intrinsic calibration and the figures it is judged by.
struct CameraCalibration {
  CameraModel camera;               ///< the intrinsics and distortion at the views' size
  double rms_px = 0;                ///< reprojection RMS over every point of every taken view [px]
  std::vector<int> view_indices;    ///< the taken views, in order
  std::vector<double> view_rms_px;  ///< each taken view's reprojection RMS [px]
};

/// Collects views of a target and calibrates a camera from them with OpenCV's calib3d (Zhang's
/// method, k1, k2, p1, p2 and optionally k3 in OpenCV's model). Views where the target is not
/// found, blurred views and near-duplicates are kept out, each with its reason.
class CameraCalibrator {
 public:
  /// Throws Error naming the key for a bad target or bad options.
  CameraCalibrator(const CalibrationTarget& target, const CameraCalibrationOptions& options = {});

  /// Looks for the target in `image` (BGR or grey, 8-bit) and takes the view when it is found,
  /// sharp and new; returns what became of it. A bad image (empty, tiny, another size) is a
  /// view not taken, never an exception. The same as record(judge(image)).
  const CalibrationView& add_view(const cv::Mat& image);

  /// What add_view would make of `image` now, without keeping it: for a window that shows
  /// each frame's verdict and takes a view on a key.
  [[nodiscard]] CalibrationView judge(const cv::Mat& image) const;

  /// Keeps `view`, as judge() judged it; judge and record one view before the next.
  const CalibrationView& record(CalibrationView view);

  /// Every view given so far.
  [[nodiscard]] const std::vector<CalibrationView>& views() const { return views_; }

  /// The number of views taken.
  [[nodiscard]] int taken() const;

  /// The size of the first image the target was found in [px]; (0, 0) before.
  [[nodiscard]] cv::Size image_size() const { return size_; }

  /// Calibrates from the taken views; nullopt when fewer than options.min_views were taken.
  /// The result is returned whatever its RMS: accepted() judges it.
  [[nodiscard]] std::optional<CameraCalibration> calibrate() const;

  /// Whether `result` is within options.max_rms_px.
  [[nodiscard]] bool accepted(const CameraCalibration& result) const;

  [[nodiscard]] const CalibrationTarget& target() const { return target_; }
  [[nodiscard]] const CameraCalibrationOptions& options() const { return options_; }

 private:
  CalibrationTarget target_;
  CameraCalibrationOptions options_;
  std::vector<CalibrationView> views_;
  cv::Size size_;
};

/// The colour (BGR) of the n-th taken view in coverage_image, from 0.
[[nodiscard]] cv::Scalar coverage_colour(int n);

/// A picture of where in the image the taken views' points were: on a dark `size` image,
/// each view's points as dots joined along the target's rows, one colour per view, so that
/// empty regions (corners the target never reached) show. BGR 8-bit.
[[nodiscard]] cv::Mat coverage_image(cv::Size size, const CalibrationTarget& target,
                                     const std::vector<CalibrationView>& views);

}  // namespace markerservo
