#include "markerservo/core/aruco_dictionary.hpp"

#include "opencv_aruco.hpp"

namespace markerservo {

// The names are listed in OpenCV's order, so a value converts by its number.
static_assert(static_cast<int>(ArucoDictionary::d4x4_50) == cv::aruco::DICT_4X4_50);
static_assert(static_cast<int>(ArucoDictionary::d7x7_1000) == cv::aruco::DICT_7X7_1000);
static_assert(static_cast<int>(ArucoDictionary::aruco_original) == cv::aruco::DICT_ARUCO_ORIGINAL);
static_assert(static_cast<int>(ArucoDictionary::apriltag_36h11) == cv::aruco::DICT_APRILTAG_36h11);

cv::Ptr<cv::aruco::Dictionary> opencv_dictionary(ArucoDictionary dictionary) {
  return cv::aruco::getPredefinedDictionary(static_cast<int>(dictionary));
}

int dictionary_size(ArucoDictionary dictionary) {
  return opencv_dictionary(dictionary)->bytesList.rows;
}

cv::Mat marker_cells(ArucoDictionary dictionary, int id) {
  const cv::Ptr<cv::aruco::Dictionary> d = opencv_dictionary(dictionary);
  cv::Mat cells;
  // One pixel per cell: OpenCV's own drawing of the code, with a border of one cell.
  cv::aruco::drawMarker(d, id, d->markerSize + 2, cells, 1);
  return cells;
}

}  // namespace markerservo
