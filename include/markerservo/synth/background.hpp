#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

#include "markerservo/core/board.hpp"

namespace markerservo {

/// What stands behind the board.
struct BackgroundOptions {
  bool clutter = true;      ///< a room: shelves, books, posters, cables, the operator
  bool distractors = true;  ///< blobs in the marker colours and two look-alike markers
};

/// Renders the static scene behind the board as an sRGB BGR image of the given size,
/// deterministic for a seed. Layout scales with the width, so every resolution shows the
/// same room. Without clutter it is a plain grey wall.
[[nodiscard]] cv::Mat render_background(const cv::Size& size, const BoardModel& board,
                                        std::uint64_t seed, const BackgroundOptions& options);

}  // namespace markerservo
