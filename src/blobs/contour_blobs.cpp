#include "markerservo/blobs/contour_blobs.hpp"

#include <opencv2/imgproc.hpp>

namespace markerservo {

std::vector<cv::RotatedRect> contour_boxes(const cv::Mat& mask, double min_area) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_LIST, cv::CHAIN_APPROX_SIMPLE);
  std::vector<cv::RotatedRect> boxes;
  for (const auto& c : contours) {
    const cv::RotatedRect box = cv::minAreaRect(c);
    if (box.size.area() >= min_area) boxes.push_back(box);
  }
  return boxes;
}

}  // namespace markerservo
