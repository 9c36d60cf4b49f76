#pragma once

#include <memory>

#include "markerservo/core/board.hpp"
#include "markerservo/detector.hpp"

namespace markerservo {

/// The detector of an apriltag board (board.kind = apriltag): libapriltag's
/// apriltag_detector_detect on the grey frame (the board's family, full resolution, one
/// thread), each tag whose id is a marker's id taken as that marker, codes of other ids
/// ignored. A marker's centre is its tag's homography centre in the image (where the
/// diagonals between its corners cross) after the found square's edges are measured again;
/// its size the square root of the found square's area scaled to the tag as printed
/// (outer_size). With options.tracking, a frame is searched first in a window around the
/// tags found in the last frame, and whole when a tag is not found there; with three tags
/// found, the fourth is predicted from their corners. Precondition: board.kind ==
/// BoardKind::apriltag.
[[nodiscard]] std::unique_ptr<Detector> make_apriltag_detector(const BoardModel& board,
                                                               const DetectorOptions& options);

}  // namespace markerservo
