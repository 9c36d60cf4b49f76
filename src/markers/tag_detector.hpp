#pragma once
// What the detectors of tag boards (aruco, apriltag) share, private to src/markers: the frame
// in grey and linear light, the window around the last tags, the board's ids, the tags'
// edges measured again, the centre and size of a tag, and a covered tag predicted from the
// other three. A library's detector adds only how it finds tags in a grey image.

#include <array>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/detector.hpp"

namespace markerservo {

/// A tag a library found: its id and its four corners [px] in the searched image, clockwise
/// in the image from the corner of the printed tag's top-left (towards the board's -x, -y).
struct TagSighting {
  int id = -1;
  std::vector<cv::Point2f> corners;
};

/// How a library's tags look to the shared part.
struct TagGeometry {
  int border_cells = 6;      ///< cells across the square whose corners the library finds
  int printed_cells = 6;     ///< cells across the tag as printed (outer_size) [-]
  bool dark_inside = true;   ///< the found square's edges: dark inside (aruco, tag36h11) or
                             ///< bright inside, dark outside (tagStandard41h12)
  bool refine_edges = true;  ///< measure the found square's edges again (refine_by_edges)
  double edge_reach = 0.7;   ///< how far either side of an edge its step is measured [cells]
};

/// A tag board's detector: Detector::detect for a library's find_tags.
class TagDetector : public Detector {
 public:
  TagDetector(const BoardModel& board, const DetectorOptions& options, TagGeometry geometry);

  Detection detect(const cv::Mat& frame) final;
  void reset() final { last_ = Detection{}; }

 protected:
  /// The tags the library finds in `grey` (CV_8UC1), corners in its pixels.
  [[nodiscard]] virtual std::vector<TagSighting> find_tags(const cv::Mat& grey) = 0;

 private:
  /// Each tag's four corners in the frame [px], in TagSighting's order.
  using Corners = std::array<std::vector<cv::Point2f>, 4>;

  Detection search(const cv::Mat& grey, const cv::Point& offset, Corners* corners_out);
  void predict_missing(Detection& det) const;
  [[nodiscard]] cv::Rect window_around_last(const cv::Size& size) const;

  BoardModel board_;
  TagGeometry geometry_;
  bool tracking_;
  std::array<int, 4> ids_{};
  Detection last_;
  Corners corners_;       // the corners of this frame's tags, where found
  cv::Mat linear_table_;  // 8-bit sRGB to linear [0, 1], CV_32F
  cv::Mat linear_;        // the frame's grey in linear light
};

/// Throws Error unless each marker's id is one of the board's `codes` ids and used once (the
/// configuration checks the same; a board built in code gets the same answer).
void check_tag_ids(const BoardModel& board, int codes);

/// Where the diagonals of the quadrilateral p0 p1 p2 p3 cross [px]: the image of the square's
/// centre under perspective; nullopt when they are parallel.
[[nodiscard]] std::optional<Eigen::Vector2d> diagonals_cross(const std::vector<cv::Point2f>& p);

/// The tag's square's edges measured again in `linear` (CV_32F, linear light) and its corners
/// put where they cross; false (the corners unchanged) when an edge cannot be measured.
/// `cells` is the found square's side in cells, the step measured `reach_cells` of a cell
/// either side of each edge (at least 1 px, at most 4).
bool refine_by_edges(const cv::Mat& linear, std::vector<cv::Point2f>& corners, int cells,
                     bool dark_inside, double reach_cells);

}  // namespace markerservo
