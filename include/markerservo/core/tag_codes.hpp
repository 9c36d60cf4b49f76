#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "markerservo/core/board.hpp"

namespace markerservo {

/// What a tag board's codes are, whichever library draws them: the count of ids, the tag as
/// printed, and the square a detector finds. Precondition of each: is_tag_board(board.kind).

/// How many codes the board's dictionary (aruco) or family (apriltag) holds [-].
[[nodiscard]] int tag_code_count(const BoardModel& board);

/// The tag `id` as printed, board.outer_size across: CV_8UC1 cells, 0 for ink and 255 for
/// paper, row 0 towards the board's -y. aruco: OpenCV's drawing with its one-cell black border
/// (marker_cells); apriltag: libapriltag's without its quiet zone (apriltag_cells).
/// Precondition: 0 <= id < tag_code_count(board).
[[nodiscard]] cv::Mat tag_cells(const BoardModel& board, int id);

/// Cells across a tag as printed (the side of tag_cells) [-].
[[nodiscard]] int tag_cells_across(const BoardModel& board);

/// Cells across the tag's code inside its black border (BoardModel::inner_size) [-]: aruco and
/// tag36h11 two fewer than printed, tagStandard41h12 the white square inside its black ring.
[[nodiscard]] int tag_code_cells(const BoardModel& board);

/// The board's codes in words: "ArUco 4x4_50", "AprilTag tag36h11".
[[nodiscard]] std::string tag_codes_name(const BoardModel& board);

}  // namespace markerservo
