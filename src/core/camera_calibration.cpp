#include "markerservo/core/camera_calibration.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "markerservo/core/error.hpp"
#include "opencv_aruco.hpp"

namespace markerservo {
namespace {

constexpr int kMinImageSide = 16;

cv::Size pattern_size(const CalibrationTarget& t) { return {t.columns, t.rows}; }

/// `image` as one 8-bit channel, or empty when it is no 8-bit image of 1, 3 or 4 channels.
cv::Mat to_grey(const cv::Mat& image) {
  if (image.empty() || image.dims != 2 || image.depth() != CV_8U) return {};
  cv::Mat grey;
  switch (image.channels()) {
    case 1:
      return image;
    case 3:
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
      return grey;
    case 4:
      cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
      return grey;
    default:
      return {};
  }
}

/// The value below which `share` of `values` lie (nearest rank); 0 for none.
float percentile(std::vector<float>& values, double share) {
  if (values.empty()) return 0.0F;
  const auto k = static_cast<std::size_t>(std::clamp(share * static_cast<double>(values.size() - 1),
                                                     0.0, static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

/// The smallest distance between neighbours along the target's rows [px].
double min_neighbour_px(const std::vector<cv::Point2f>& points, int columns) {
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    if (static_cast<int>((i + 1) % static_cast<std::size_t>(columns)) == 0) continue;
    d = std::min(d, static_cast<double>(cv::norm(points[i + 1] - points[i])));
  }
  return d;
}

/// The centres of the dark dots in `grey` [px]: regions darker than their surroundings
/// (an adaptive threshold) that are filled ellipses, each centre the darkness-weighted
/// centroid of its dot, which an anti-aliased edge does not bias.
std::vector<cv::Point2f> dark_dots(const cv::Mat& grey) {
  const int side = std::min(grey.cols, grey.rows);
  const int block = std::max(3, side / 8) | 1;
  cv::Mat dark;
  cv::adaptiveThreshold(grey, dark, 255, cv::ADAPTIVE_THRESH_MEAN_C, cv::THRESH_BINARY_INV, block,
                        12);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  // Outer boundaries at every depth: the dots lie inside the ring of wall that the threshold
  // marks around a bright sheet.
  cv::findContours(dark, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  std::vector<cv::Point2f> centres;
  const double max_area = 0.05 * grey.cols * grey.rows;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    const std::vector<cv::Point>& c = contours[i];
    if (hierarchy[i][3] >= 0 || c.size() < 8) continue;  // a hole's boundary
    const double area = cv::contourArea(c);
    if (area < 8 || area > max_area) continue;
    // A region cut by the frame's edge is no whole dot (and may be the wall in a corner).
    const cv::Rect bounds = cv::boundingRect(c);
    if (bounds.x <= 0 || bounds.y <= 0 || bounds.br().x >= grey.cols ||
        bounds.br().y >= grey.rows) {
      continue;
    }
    const cv::RotatedRect e = cv::fitEllipse(c);
    const double ellipse_area = CV_PI * e.size.width * e.size.height / 4;
    const double minor = std::min(e.size.width, e.size.height);
    const double major = std::max(e.size.width, e.size.height);
    if (!(ellipse_area > 0) || std::abs(area / ellipse_area - 1) > 0.15 || minor < 0.2 * major) {
      continue;
    }
    // Darkness below the paper around the dot, summed over a box a little larger than it.
    const cv::Rect box =
        (bounds + cv::Size(4, 4) - cv::Point(2, 2)) & cv::Rect(0, 0, grey.cols, grey.rows);
    const cv::Mat patch = grey(box);
    double paper = 0;
    cv::minMaxLoc(patch, nullptr, &paper);
    cv::Mat inside = cv::Mat::zeros(box.size(), CV_8UC1);
    cv::ellipse(inside,
                cv::RotatedRect(e.center - cv::Point2f(box.tl()),
                                cv::Size2f(e.size.width + 3, e.size.height + 3), e.angle),
                255, cv::FILLED);
    double sum = 0, sx = 0, sy = 0;
    for (int y = 0; y < box.height; ++y) {
      for (int x = 0; x < box.width; ++x) {
        if (inside.at<std::uint8_t>(y, x) == 0) continue;
        const double w = paper - patch.at<std::uint8_t>(y, x);
        sum += w;
        sx += w * x;
        sy += w * y;
      }
    }
    if (sum <= 0) continue;
    centres.emplace_back(static_cast<float>(box.x + sx / sum),
                         static_cast<float>(box.y + sy / sum));
  }
  return centres;
}

/// OpenCV's board of the target: (columns + 1) x (rows + 1) squares.
cv::Ptr<cv::aruco::CharucoBoard> charuco_board(const CalibrationTarget& t) {
  return cv::aruco::CharucoBoard::create(t.columns + 1, t.rows + 1, static_cast<float>(t.spacing),
                                         static_cast<float>(t.spacing * t.marker_ratio),
                                         opencv_dictionary(t.dictionary));
}

std::optional<TargetImage> find_charuco(const cv::Mat& grey, const CalibrationTarget& target) {
  try {
    const cv::Ptr<cv::aruco::CharucoBoard> board = charuco_board(target);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(grey, board->dictionary, corners, marker_ids);
    if (marker_ids.size() < 2) return std::nullopt;
    // Codes of the dictionary that the board does not hold are another board's (or misreads).
    const int codes = static_cast<int>(board->ids.size());
    for (std::size_t k = marker_ids.size(); k-- > 0;) {
      if (marker_ids[k] < codes) continue;
      marker_ids.erase(marker_ids.begin() + static_cast<std::ptrdiff_t>(k));
      corners.erase(corners.begin() + static_cast<std::ptrdiff_t>(k));
    }
    std::vector<cv::Point2f> points;
    std::vector<int> ids;
    // Each corner from the homography of the codes beside it, then refined (cornerSubPix).
    cv::aruco::interpolateCornersCharuco(corners, marker_ids, grey, board, points, ids);
    if (static_cast<int>(ids.size()) < min_charuco_points(target) ||
        cv::aruco::testCharucoCornersCollinear(board, ids)) {
      return std::nullopt;
    }
    // OpenCV 4.6 returns the corners half a pixel off, towards +x and +y (measured on rendered
    // views; the codes' contour corners are the pixels' own). They are refined again here as the
    // chessboard's are, in a window that stays clear of the codes: a code begins
    // (1 - marker_ratio) / 2 of a square from each corner, the square's size in pixels read off
    // the codes found.
    double code_side = 0;
    for (const std::vector<cv::Point2f>& c : corners) {
      for (std::size_t k = 0; k < 4; ++k) code_side += cv::norm(c[k] - c[(k + 1) % 4]);
    }
    code_side /= 4.0 * static_cast<double>(corners.size());
    const double gap = code_side / target.marker_ratio * (1 - target.marker_ratio) / 2;
    const int half = std::clamp(static_cast<int>(gap * 0.9), 2, 11);
    cv::cornerSubPix(grey, points, {half, half}, {-1, -1},
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    // In the order of their numbers, as the other patterns give them.
    std::vector<std::size_t> order(ids.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
    TargetImage result;
    for (const std::size_t k : order) {
      result.points.push_back(points[k]);
      result.ids.push_back(ids[k]);
    }
    return result;
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
}

}  // namespace

void check_target(const CalibrationTarget& target) {
  const auto count = [](const char* key, int value, int lo) {
    if (value < lo || value > 50) {
      throw Error(fmt::format("{} = {}: must be an integer in [{}, 50]", key, value, lo));
    }
  };
  const int least = target.pattern == TargetPattern::asymmetric_circles ? 3 : 2;
  count("rows", target.rows, least);
  count("columns", target.columns, 2);
  if (!(target.spacing >= 0.001 && target.spacing <= 1.0)) {
    throw Error(fmt::format("spacing = {:g}: must be a number in [0.001, 1] m", target.spacing));
  }
  if (target.pattern != TargetPattern::charuco) return;
  if (!(target.marker_ratio >= 0.3 && target.marker_ratio <= 0.9)) {
    throw Error(
        fmt::format("marker_ratio = {:g}: must be a number in [0.3, 0.9]", target.marker_ratio));
  }
  if (target.rows % 2 != 0) {
    throw Error(fmt::format(
        "rows = {}: must be even for a ChArUco target (an odd number of lines of squares down "
        "it); OpenCV 4.6 lays out a board with an even number of them unlike its earlier "
        "versions and other tools",
        target.rows));
  }
  const int white = ((target.rows + 1) * (target.columns + 1)) / 2;
  const int codes = dictionary_size(target.dictionary);
  if (white > codes) {
    throw Error(fmt::format(
        "dictionary = {}: holds {} codes, fewer than the {} white squares of {} x {} squares",
        enum_name(target.dictionary), codes, white, target.columns + 1, target.rows + 1));
  }
}

std::vector<CharucoMarker> charuco_markers(const CalibrationTarget& target) {
  std::vector<CharucoMarker> markers;
  if (target.pattern != TargetPattern::charuco) return markers;
  const double s = target.spacing;
  // OpenCV's CharucoBoard: a code in each white square, numbered row by row from the top
  // left; its frame has the first inner corner at (s, s), this one at (0, 0).
  int id = 0;
  for (long j = -1; j < target.rows; ++j) {
    for (long i = -1; i < target.columns; ++i) {
      if (black_square(i, j)) continue;
      markers.push_back({id,
                         {(static_cast<double>(i) + 0.5) * s, (static_cast<double>(j) + 0.5) * s},
                         target.marker_ratio * s,
                         marker_cells(target.dictionary, id)});
      ++id;
    }
  }
  return markers;
}

int min_charuco_points(const CalibrationTarget& target) {
  return std::max(6, target.rows * target.columns / 4);
}

double dot_diameter(const CalibrationTarget& target) {
  switch (target.pattern) {
    case TargetPattern::chessboard:
      return 0.0;
    case TargetPattern::circles:
      return 0.6 * target.spacing;
    case TargetPattern::asymmetric_circles:
      return 0.7 * target.spacing;
    case TargetPattern::charuco:
      return 0.0;
  }
  return 0.0;
}

std::vector<cv::Point3f> target_points(const CalibrationTarget& target) {
  std::vector<cv::Point3f> points;
  points.reserve(static_cast<std::size_t>(target.rows * target.columns));
  const auto s = static_cast<float>(target.spacing);
  for (int i = 0; i < target.rows; ++i) {
    for (int j = 0; j < target.columns; ++j) {
      // OpenCV's asymmetric grid: rows one spacing apart, every other one shifted by one.
      const float x = target.pattern == TargetPattern::asymmetric_circles
                          ? static_cast<float>(2 * j + i % 2) * s
                          : static_cast<float>(j) * s;
      points.emplace_back(x, static_cast<float>(i) * s, 0.0F);
    }
  }
  return points;
}

std::optional<TargetImage> find_target(const cv::Mat& image, const CalibrationTarget& target) {
  const cv::Mat grey = to_grey(image);
  if (grey.empty() || grey.cols < kMinImageSide || grey.rows < kMinImageSide) return std::nullopt;
  if (target.pattern == TargetPattern::charuco) return find_charuco(grey, target);
  std::vector<cv::Point2f> points;
  bool found = false;
  try {
    switch (target.pattern) {
      case TargetPattern::chessboard:
        found = cv::findChessboardCorners(
            grey, pattern_size(target), points,
            cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
        if (found) {
          // The window must stay inside the squares next to the corner.
          const double side = min_neighbour_px(points, target.columns);
          const int half = std::clamp(static_cast<int>(side * 0.4), 2, 11);
          cv::cornerSubPix(
              grey, points, {half, half}, {-1, -1},
              cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
        }
        break;
      case TargetPattern::charuco:
        break;
      case TargetPattern::circles:
      case TargetPattern::asymmetric_circles: {
        const int grid = target.pattern == TargetPattern::circles ? cv::CALIB_CB_SYMMETRIC_GRID
                                                                  : cv::CALIB_CB_ASYMMETRIC_GRID;
        // The dots found here, not by OpenCV's blob detector, which loses large dots of a
        // tilted target; OpenCV orders them into the grid.
        const std::vector<cv::Point2f> dots = dark_dots(grey);
        if (dots.size() < static_cast<std::size_t>(target.rows * target.columns)) break;
        found = cv::findCirclesGrid(dots, pattern_size(target), points, grid, nullptr);
        break;
      }
    }
  } catch (const cv::Exception&) {
    // OpenCV's finders assert on odd inputs; a bad frame is "nothing found".
    return std::nullopt;
  }
  if (!found || points.size() != static_cast<std::size_t>(target.rows * target.columns)) {
    return std::nullopt;
  }
  TargetImage result{std::move(points), {}};
  result.ids.resize(result.points.size());
  for (std::size_t k = 0; k < result.ids.size(); ++k) result.ids[k] = static_cast<int>(k);
  return result;
}

double edge_width_px(const cv::Mat& grey, const std::vector<cv::Point2f>& points) {
  if (grey.empty() || grey.type() != CV_8UC1 || points.size() < 3) return 0.0;
  std::vector<cv::Point> hull;
  std::vector<cv::Point> ints;
  for (const cv::Point2f& p : points) ints.emplace_back(cvRound(p.x), cvRound(p.y));
  cv::convexHull(ints, hull);
  const cv::Rect box = cv::boundingRect(hull) & cv::Rect(0, 0, grey.cols, grey.rows);
  if (box.width < 3 || box.height < 3) return 0.0;
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
  for (cv::Point& p : hull) p -= box.tl();
  cv::fillConvexPoly(mask, hull, 255);
  const cv::Mat roi = grey(box);
  cv::Mat dx, dy;
  // Sobel's 3x3 kernel weighs the difference 8 times: 1/8 gives grey levels per pixel.
  cv::Sobel(roi, dx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(roi, dy, CV_32F, 0, 1, 3, 1.0 / 8);
  std::vector<float> levels;
  std::array<std::vector<float>, 4> slopes;
  const auto r = static_cast<float>(1.0 / std::sqrt(2.0));
  // The outermost ring of the box has one-sided gradients: left out.
  for (int y = 1; y + 1 < box.height; ++y) {
    for (int x = 1; x + 1 < box.width; ++x) {
      if (mask.at<std::uint8_t>(y, x) == 0) continue;
      const float gx = dx.at<float>(y, x);
      const float gy = dy.at<float>(y, x);
      levels.push_back(roi.at<std::uint8_t>(y, x));
      slopes[0].push_back(std::abs(gx));
      slopes[1].push_back(std::abs(gy));
      slopes[2].push_back(std::abs(gx + gy) * r);
      slopes[3].push_back(std::abs(gx - gy) * r);
    }
  }
  if (levels.size() < 16) return 0.0;
  const double contrast = percentile(levels, 0.95) - percentile(levels, 0.05);
  if (contrast <= 0) return 0.0;
  double steepest = std::numeric_limits<double>::infinity();
  for (std::vector<float>& s : slopes) steepest = std::min<double>(steepest, percentile(s, 0.995));
  return steepest > 0 ? contrast / steepest : std::numeric_limits<double>::infinity();
}

double view_shift_px(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  if (a.empty() || a.size() != b.size()) return std::numeric_limits<double>::infinity();
  double same = 0, reversed = 0;
  const std::size_t n = a.size();
  for (std::size_t i = 0; i < n; ++i) {
    same += cv::norm(a[i] - b[i]);
    reversed += cv::norm(a[i] - b[n - 1 - i]);
  }
  return std::min(same, reversed) / static_cast<double>(n);
}

double view_shift_px(const TargetImage& a, const TargetImage& b) {
  if (a.ids == b.ids) return view_shift_px(a.points, b.points);
  double sum = 0;
  int shared = 0;
  // Both id lists ascend: a merge finds the points both views show.
  for (std::size_t i = 0, j = 0; i < a.ids.size() && j < b.ids.size();) {
    if (a.ids[i] < b.ids[j]) {
      ++i;
    } else if (b.ids[j] < a.ids[i]) {
      ++j;
    } else {
      sum += cv::norm(a.points[i] - b.points[j]);
      ++shared;
      ++i;
      ++j;
    }
  }
  return shared < 4 ? std::numeric_limits<double>::infinity() : sum / shared;
}

void check_calibration_options(const CameraCalibrationOptions& o) {
  const auto positive = [](const char* key, double v) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw Error(fmt::format("{} = {:g}: must be a number > 0", key, v));
    }
  };
  positive("max_edge_width_px", o.max_edge_width_px);
  positive("max_rms_px", o.max_rms_px);
  if (!(o.min_shift_px >= 0) || !std::isfinite(o.min_shift_px)) {
    throw Error(fmt::format("min_shift_px = {:g}: must be a number >= 0", o.min_shift_px));
  }
  if (o.min_views < 3) {
    throw Error(fmt::format("min_views = {}: must be an integer >= 3", o.min_views));
  }
}

CameraCalibrator::CameraCalibrator(const CalibrationTarget& target,
                                   const CameraCalibrationOptions& options)
    : target_(target), options_(options) {
  check_target(target_);
  check_calibration_options(options_);
}

CalibrationView CameraCalibrator::judge(const cv::Mat& image) const {
  CalibrationView v;
  v.index = static_cast<int>(views_.size());
  v.size = image.size();
  if (!size_.empty() && !image.empty() && image.size() != size_) {
    v.status = ViewStatus::wrong_size;
    return v;
  }
  std::optional<TargetImage> found = find_target(image, target_);
  if (!found) {
    v.status = ViewStatus::not_found;
    return v;
  }
  v.found = std::move(*found);
  v.edge_width_px = edge_width_px(to_grey(image), v.found.points);
  v.shift_px = 0;
  for (const CalibrationView& other : views_) {
    if (other.status != ViewStatus::taken) continue;
    const double d = view_shift_px(v.found, other.found);
    if (v.nearest < 0 || d < v.shift_px) {
      v.shift_px = d;
      v.nearest = other.index;
    }
  }
  if (v.edge_width_px > options_.max_edge_width_px) {
    v.status = ViewStatus::blurred;
  } else if (v.nearest >= 0 && v.shift_px < options_.min_shift_px) {
    v.status = ViewStatus::duplicate;
  } else {
    v.status = ViewStatus::taken;
  }
  return v;
}

const CalibrationView& CameraCalibrator::record(CalibrationView view) {
  view.index = static_cast<int>(views_.size());
  // The first view with the target sets the size: a stray small image before it does not.
  if (size_.empty() && !view.found.points.empty()) size_ = view.size;
  return views_.emplace_back(std::move(view));
}

const CalibrationView& CameraCalibrator::add_view(const cv::Mat& image) {
  return record(judge(image));
}

int CameraCalibrator::taken() const {
  return static_cast<int>(std::count_if(views_.begin(), views_.end(), [](const CalibrationView& v) {
    return v.status == ViewStatus::taken;
  }));
}

std::optional<CameraCalibration> CameraCalibrator::calibrate() const {
  if (taken() < options_.min_views) return std::nullopt;
  const std::vector<cv::Point3f> object = target_points(target_);
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> images;
  CameraCalibration result;
  for (const CalibrationView& v : views_) {
    if (v.status != ViewStatus::taken) continue;
    std::vector<cv::Point3f>& o = objects.emplace_back();
    for (const int id : v.found.ids) o.push_back(object[static_cast<std::size_t>(id)]);
    images.push_back(v.found.points);
    result.view_indices.push_back(v.index);
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  const int flags = options_.estimate_k3 ? 0 : cv::CALIB_FIX_K3;
  try {
    result.rms_px = cv::calibrateCamera(
        objects, images, size_, K, D, rvecs, tvecs, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw Failure(fmt::format("the calibration failed in OpenCV ({})", e.err));
  }
  CameraModel& c = result.camera;
  c.width = size_.width;
  c.height = size_.height;
  c.fx = K.at<double>(0, 0);
  c.fy = K.at<double>(1, 1);
  c.cx = K.at<double>(0, 2);
  c.cy = K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) c.distortion[static_cast<std::size_t>(i)] = D.at<double>(i);
  for (std::size_t i = 0; i < images.size(); ++i) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(objects[i], rvecs[i], tvecs[i], K, D, projected);
    double sum = 0;
    for (std::size_t k = 0; k < projected.size(); ++k) {
      const cv::Point2f e = projected[k] - images[i][k];
      sum += e.dot(e);
    }
    result.view_rms_px.push_back(std::sqrt(sum / static_cast<double>(projected.size())));
  }
  return result;
}

bool CameraCalibrator::accepted(const CameraCalibration& result) const {
  return std::isfinite(result.rms_px) && result.rms_px <= options_.max_rms_px;
}

cv::Scalar coverage_colour(int n) {
  // Hues a golden angle apart: neighbouring views never share a colour.
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((n * 137 / 2) % 180, 200, 255));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

cv::Mat coverage_image(cv::Size size, const CalibrationTarget& target,
                       const std::vector<CalibrationView>& views) {
  cv::Mat image(size, CV_8UC3, cv::Scalar(24, 24, 24));
  // Thirds of the frame, faint, to read the coverage against.
  for (int k = 1; k < 3; ++k) {
    cv::line(image, {size.width * k / 3, 0}, {size.width * k / 3, size.height - 1},
             cv::Scalar(60, 60, 60));
    cv::line(image, {0, size.height * k / 3}, {size.width - 1, size.height * k / 3},
             cv::Scalar(60, 60, 60));
  }
  int taken = 0;
  for (const CalibrationView& v : views) {
    if (v.status != ViewStatus::taken) continue;
    const cv::Scalar colour = coverage_colour(taken++);
    // Each point by its number, so that a view showing part of a ChArUco target draws it.
    std::vector<std::optional<cv::Point>> at(
        static_cast<std::size_t>(target.rows * target.columns));
    for (std::size_t k = 0; k < v.found.ids.size(); ++k) {
      const cv::Point2f p = v.found.points[k];
      at[static_cast<std::size_t>(v.found.ids[k])] =
          cv::Point(cvRound(p.x * 16), cvRound(p.y * 16));
    }
    for (std::size_t k = 0; k < at.size(); ++k) {
      if (!at[k]) continue;
      const bool row_goes_on = (k + 1) % static_cast<std::size_t>(target.columns) != 0;
      if (row_goes_on && at[k + 1]) cv::line(image, *at[k], *at[k + 1], colour, 1, cv::LINE_AA, 4);
      cv::circle(image, *at[k], 3 * 16, colour, cv::FILLED, cv::LINE_AA, 4);
    }
  }
  cv::putText(image, fmt::format("{} view{}", taken, taken == 1 ? "" : "s"), {8, 20},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
  return image;
}

}  // namespace markerservo
