#pragma once

#include <memory>

#include "markerservo/core/board.hpp"
#include "markerservo/detector.hpp"

namespace markerservo {

/// The detector of an aruco board (board.kind = aruco): OpenCV's ArUco detection with
/// sub-pixel corners, each tag of the board's dictionary whose id is a marker's id taken as
/// that marker, codes of other ids ignored. A marker's centre is its tag's centre in the
/// image, where the diagonals between its corners cross (the image of the square's centre
/// under perspective); its size the square root of the tag's area in the image (border
/// included: the outer square). With options.tracking, a frame is searched first in a window
/// around the tags found in the last frame, and whole when a tag is not found there.
/// Precondition: board.kind == BoardKind::aruco.
[[nodiscard]] std::unique_ptr<Detector> make_aruco_detector(const BoardModel& board,
                                                            const DetectorOptions& options);

}  // namespace markerservo
