// The detector of ArUco tag boards: OpenCV's detectMarkers, the four ids of the board.
#include "markerservo/markers/aruco_detector.hpp"

#include "../core/opencv_aruco.hpp"
#include "markerservo/core/aruco_dictionary.hpp"
#include "tag_detector.hpp"

namespace markerservo {
namespace {

class ArucoDetector final : public TagDetector {
 public:
  ArucoDetector(const BoardModel& board, const DetectorOptions& options, int cells)
      : TagDetector(board, options, {cells, cells, true, true, 0.7}),
        dictionary_(opencv_dictionary(board.dictionary)),
        parameters_(cv::aruco::DetectorParameters::create()) {
    parameters_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    parameters_->cornerRefinementWinSize = kCornerWindow;
    parameters_->cornerRefinementMaxIterations = 100;
    parameters_->cornerRefinementMinAccuracy = 1e-3;
    // The code is read from the tag warped to this many pixels per cell: OpenCV's 4 misread
    // one tag in fifteen of a board at 0.8 m (4.7 px per cell) in clean synthetic frames.
    parameters_->perspectiveRemovePixelPerCell = 8;
  }

 private:
  std::vector<TagSighting> find_tags(const cv::Mat& grey) override {
    std::vector<std::vector<cv::Point2f>> corners, rejected;
    std::vector<int> ids;
    cv::aruco::detectMarkers(grey, dictionary_, corners, ids, parameters_, rejected);
    // OpenCV's corners go clockwise from the code's top-left, TagSighting's order.
    std::vector<TagSighting> tags;
    for (std::size_t i = 0; i < ids.size(); ++i) tags.push_back({ids[i], std::move(corners[i])});
    return tags;
  }

  // Half the side of the window in which a corner is refined [px]: it must not reach past
  // the tag's black border into the code, whose edges would pull the corner.
  static constexpr int kCornerWindow = 3;

  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> parameters_;
};

}  // namespace

std::unique_ptr<Detector> make_aruco_detector(const BoardModel& board,
                                              const DetectorOptions& options) {
  check_tag_ids(board, dictionary_size(board.dictionary));
  return std::make_unique<ArucoDetector>(board, options, marker_cells(board.dictionary, 0).rows);
}

}  // namespace markerservo
