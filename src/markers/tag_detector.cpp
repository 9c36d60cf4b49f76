// What the tag boards' detectors share: tracking, ids, edges, centres and the prediction.
#include "tag_detector.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "markerservo/core/colour.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

/// The area of the quadrilateral [px^2] (shoelace).
double quad_area(const std::vector<cv::Point2f>& p) {
  double twice = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const cv::Point2f& q = p[i];
    const cv::Point2f& r = p[(i + 1) % 4];
    twice += static_cast<double>(q.x) * r.y - static_cast<double>(r.x) * q.y;
  }
  return 0.5 * std::abs(twice);
}

/// The value of `image` (CV_32F) at (x, y), bilinear; nullopt outside.
std::optional<float> sample(const cv::Mat& image, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.cols || y0 + 1 >= image.rows) return std::nullopt;
  const auto fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// The window's margin beyond the last tags' centres: a tag's size times kReach, plus kMargin
// pixels (half a tag holds the tag itself, the rest its motion in one frame).
constexpr double kReach = 1.5;
constexpr double kMargin = 8.0;

}  // namespace

std::optional<Eigen::Vector2d> diagonals_cross(const std::vector<cv::Point2f>& p) {
  const Eigen::Vector2d a(p[0].x, p[0].y), b(p[1].x, p[1].y), c(p[2].x, p[2].y), d(p[3].x, p[3].y);
  // a + s (c - a) = b + t (d - b)
  const Eigen::Vector2d u = c - a, v = d - b, w = b - a;
  const double den = u.x() * v.y() - u.y() * v.x();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double s = (w.x() * v.y() - w.y() * v.x()) / den;
  return Eigen::Vector2d(a + s * u);
}

/// Along each edge, every pixel between its corners, the step from the dark side to the
/// bright one in linear light, whose place the area under the profile gives exactly for an
/// antialiased or blurred step (the image is the mean of the scene over each pixel), within
/// `reach_cells` of a cell either side of the edge; a line through those places per edge. A
/// library's corners, from a gradient window that reaches the code's cells or from fitted segments,
/// are off by a few tenths of a pixel.
bool refine_by_edges(const cv::Mat& linear, std::vector<cv::Point2f>& corners, int cells,
                     bool dark_inside, double reach_cells) {
  if (corners.size() != 4) return false;
  std::array<Eigen::Vector2d, 4> p;
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    p[i] = {corners[i].x, corners[i].y};
    mid += 0.25 * p[i];
  }
  // Each edge as a point and a direction (a0 + t d).
  std::array<Eigen::Vector2d, 4> on, along;
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d a = p[i], b = p[(i + 1) % 4];
    const double length = (b - a).norm();
    if (!(length > 4.0)) return false;
    const Eigen::Vector2d d = (b - a) / length;
    Eigen::Vector2d n(-d.y(), d.x());
    // From the dark side to the bright one: outwards when the square is dark inside.
    if ((n.dot(0.5 * (a + b) - mid) < 0) == dark_inside) n = -n;
    const double reach = std::clamp(reach_cells * length / cells, 1.0, 4.0);
    constexpr double kStep = 0.125;
    std::vector<Eigen::Vector2d> points;
    for (double t = reach + 1.0; t <= length - reach - 1.0; t += 1.0) {
      const Eigen::Vector2d base = a + t * d;
      const auto dark = sample(linear, base.x() - reach * n.x(), base.y() - reach * n.y());
      const auto bright = sample(linear, base.x() + reach * n.x(), base.y() + reach * n.y());
      if (!dark || !bright || !(*bright - *dark > 0.05f)) continue;
      double area = 0;
      bool inside = true;
      for (double s = -reach + 0.5 * kStep; s < reach; s += kStep) {
        const auto v = sample(linear, base.x() + s * n.x(), base.y() + s * n.y());
        if (!v) {
          inside = false;
          break;
        }
        area += kStep * std::clamp((*v - *dark) / (*bright - *dark), 0.0f, 1.0f);
      }
      if (inside) points.push_back(base + (reach - area) * n);
    }
    if (points.size() < 3) return false;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& q : points) c += q / static_cast<double>(points.size());
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (const Eigen::Vector2d& q : points) scatter += (q - c) * (q - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    on[i] = c;
    along[i] = eig.eigenvectors().col(1);
  }
  // Corner i lies where edge i-1 (from corner i-1) and edge i cross.
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t j = (i + 3) % 4;
    Eigen::Matrix2d m;
    m << along[j], -along[i];
    if (std::abs(m.determinant()) < 1e-6) return false;
    const Eigen::Vector2d st = m.inverse() * (on[i] - on[j]);
    const Eigen::Vector2d q = on[j] + st.x() * along[j];
    if ((q - p[i]).norm() > 2.0) return false;  // not the corner the library found
    p[i] = q;
  }
  for (std::size_t i = 0; i < 4; ++i) {
    corners[i] = {static_cast<float>(p[i].x()), static_cast<float>(p[i].y())};
  }
  return true;
}

void check_tag_ids(const BoardModel& board, int codes) {
  for (std::size_t k = 0; k < 4; ++k) {
    const int id = board.markers[k].id;
    if (id < 0 || id >= codes) {
      throw Error(fmt::format("board.markers.{}.id = {}: must be an integer in [0, {}]",
                              kMarkerNames[k], id, codes - 1));
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (board.markers[j].id == id) {
        throw Error(fmt::format("board.markers.{}.id = {}: board.markers.{}.id is the same",
                                kMarkerNames[k], id, kMarkerNames[j]));
      }
    }
  }
}

TagDetector::TagDetector(const BoardModel& board, const DetectorOptions& options,
                         TagGeometry geometry)
    : board_(board),
      geometry_(geometry),
      tracking_(options.tracking),
      linear_table_(1, 256, CV_32F) {
  // 8-bit sRGB to linear light, for cv::LUT.
  for (int i = 0; i < 256; ++i) {
    linear_table_.at<float>(0, i) = srgb_to_linear_table()[static_cast<std::size_t>(i)];
  }
  for (std::size_t k = 0; k < 4; ++k) ids_[k] = board.markers[k].id;
}

Detection TagDetector::detect(const cv::Mat& frame) {
  if (frame.empty() || frame.type() != CV_8UC3 || frame.dims != 2 || frame.cols < 8 ||
      frame.rows < 8) {
    reset();
    return {};
  }
  cv::Mat grey;
  cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  if (geometry_.refine_edges) cv::LUT(grey, linear_table_, linear_);
  Detection det;
  if (tracking_ && last_.found() > 0) {
    const cv::Rect window = window_around_last(grey.size());
    if (window.area() > 0) {
      det = search(grey(window), window.tl(), &corners_);
      det.tracked = det.found() == 4;
    }
  }
  if (det.found() < 4) {
    Corners whole_corners;
    const Detection whole = search(grey, {0, 0}, &whole_corners);
    // Keep what the window found of a tag the whole frame missed (a tiny one).
    for (std::size_t k = 0; k < 4; ++k) {
      if (whole.markers[k].status != MarkerStatus::found) continue;
      det.markers[k] = whole.markers[k];
      corners_[k] = whole_corners[k];
    }
    det.tracked = false;
  }
  if (det.found() == 3) predict_missing(det);
  last_ = det;
  return det;
}

/// The tag that was not found, from the other three: the homography of their twelve corners
/// from the board's plane, applied to its centre. Predicted, never found: the control laws
/// measure only what was found.
void TagDetector::predict_missing(Detection& det) const {
  std::vector<cv::Point2f> plane, image;
  // The found square's half side on the board [m].
  const double h = 0.5 * board_.outer_size * geometry_.border_cells / geometry_.printed_cells;
  for (std::size_t k = 0; k < 4; ++k) {
    if (det.markers[k].status != MarkerStatus::found || corners_[k].size() != 4) continue;
    const Eigen::Vector2d c = board_.markers[k].position;
    for (const Eigen::Vector2d& d : {Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h),
                                     Eigen::Vector2d(h, h), Eigen::Vector2d(-h, h)}) {
      plane.emplace_back(static_cast<float>(c.x() + d.x()), static_cast<float>(c.y() + d.y()));
    }
    image.insert(image.end(), corners_[k].begin(), corners_[k].end());
  }
  if (plane.size() != 12) return;
  cv::Mat H;
  try {
    H = cv::findHomography(plane, image, 0);
  } catch (const cv::Exception&) {
    return;
  }
  if (H.empty()) return;
  for (std::size_t k = 0; k < 4; ++k) {
    if (det.markers[k].status == MarkerStatus::found) continue;
    const Eigen::Vector2d c = board_.markers[k].position;
    std::vector<cv::Point2d> at;
    cv::perspectiveTransform(std::vector<cv::Point2d>{{c.x(), c.y()}}, at, H);
    const Eigen::Vector2d uv(at[0].x, at[0].y);
    if (!uv.allFinite()) continue;
    det.markers[k] = {MarkerStatus::predicted, uv, 0.0};
  }
}

/// The tags in `grey`, whose pixel (0, 0) is the frame's `offset`; their corners into
/// `corners_out` (in the frame's pixels).
Detection TagDetector::search(const cv::Mat& grey, const cv::Point& offset, Corners* corners_out) {
  std::vector<TagSighting> tags = find_tags(grey);
  Detection det;
  std::array<int, 4> seen{};
  for (TagSighting& tag : tags) {
    const auto k =
        static_cast<std::size_t>(std::find(ids_.begin(), ids_.end(), tag.id) - ids_.begin());
    if (k >= 4 || tag.corners.size() != 4) continue;  // a code of another id: not the board's
    ++seen[k];
    for (cv::Point2f& p : tag.corners) p += cv::Point2f(offset);
    if (geometry_.refine_edges) {
      static_cast<void>(refine_by_edges(linear_, tag.corners, geometry_.border_cells,
                                        geometry_.dark_inside, geometry_.edge_reach));
    }

    const std::optional<Eigen::Vector2d> centre = diagonals_cross(tag.corners);
    if (!centre || !centre->allFinite()) continue;
    // The side as the depth estimates take it: of the tag as printed (outer_size).
    const double side = std::sqrt(quad_area(tag.corners)) * geometry_.printed_cells /
                        static_cast<double>(geometry_.border_cells);
    det.markers[k] = {MarkerStatus::found, *centre, side};
    (*corners_out)[k] = tag.corners;
  }
  // A board's id seen twice: which one is the board's is unknown, so neither is taken.
  for (std::size_t k = 0; k < 4; ++k) {
    if (seen[k] > 1) det.markers[k] = MarkerObservation{};
  }
  return det;
}

/// The bounding box of the tags found in the last frame, grown by kReach of the largest tag's
/// size on each side (the board's motion in one frame), inside the frame.
cv::Rect TagDetector::window_around_last(const cv::Size& size) const {
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18, side = 0;
  for (const MarkerObservation& m : last_.markers) {
    if (m.status != MarkerStatus::found) continue;
    u0 = std::min(u0, m.uv.x());
    v0 = std::min(v0, m.uv.y());
    u1 = std::max(u1, m.uv.x());
    v1 = std::max(v1, m.uv.y());
    side = std::max(side, m.size_px);
  }
  const double pad = kReach * side + kMargin;
  const cv::Rect box(static_cast<int>(std::floor(u0 - pad)), static_cast<int>(std::floor(v0 - pad)),
                     static_cast<int>(std::ceil(u1 - u0 + 2 * pad)) + 1,
                     static_cast<int>(std::ceil(v1 - v0 + 2 * pad)) + 1);
  return box & cv::Rect(0, 0, size.width, size.height);
}

}  // namespace markerservo
