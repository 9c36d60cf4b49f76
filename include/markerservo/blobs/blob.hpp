#pragma once

#include <Eigen/Core>
#include <bitset>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace markerservo {

/// A connected region of one colour class, with its moments in image pixels.
struct Blob {
  std::uint8_t cls = 0;                                  ///< colour class (ColourLut numbering)
  double area = 0;                                       ///< area [px^2] (cells times step^2)
  Eigen::Vector2d centroid{0, 0};                        ///< [px]
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();  ///< second central moments [px^2]
  cv::Rect box;                 ///< bounding box [px], inclusive of the sampled cells
  bool touches_border = false;  ///< reaches the edge of the searched region
};

/// Which classes find_blobs looks at: bit c for class c.
using ClassSet = std::bitset<256>;

/// The 8-connected regions of equal class, among `wanted`, in a class image whose cell
/// (i, j) samples image pixel origin + step * (i, j). Regions of fewer than `min_cells`
/// cells are dropped. Run lengths and union-find: the cost grows with the number of runs,
/// not pixels.
[[nodiscard]] std::vector<Blob> find_blobs(const cv::Mat& classes, cv::Point origin, int step,
                                           const ClassSet& wanted, int min_cells = 1);

}  // namespace markerservo
