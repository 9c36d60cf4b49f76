#include "markerservo/classify/hsv_threshold.hpp"

#include <opencv2/imgproc.hpp>

namespace markerservo {

cv::Mat thesis_mask(const cv::Mat& hsv, const HsvRange& r) {
  cv::Mat mask;
  if (r.wraps()) {
    cv::Mat high;
    cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(180, r.s_hi, r.v_hi), high);
    cv::inRange(hsv, cv::Scalar(0, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi), mask);
    mask |= high;
  } else {
    cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi), mask);
  }
  cv::GaussianBlur(mask, mask, {3, 3}, 0);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {3, 3});
  cv::dilate(mask, mask, kernel, {-1, -1}, 2);
  cv::threshold(mask, mask, 230, 255, cv::THRESH_BINARY);
  return mask;
}

}  // namespace markerservo
