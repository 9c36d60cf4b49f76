#include "markerservo/core/tag_codes.hpp"

#include <fmt/format.h>

#include "markerservo/core/apriltag_family.hpp"
#include "markerservo/core/aruco_dictionary.hpp"

namespace markerservo {

int tag_code_count(const BoardModel& board) {
  return board.kind == BoardKind::apriltag ? apriltag_family_size(board.family)
                                           : dictionary_size(board.dictionary);
}

cv::Mat tag_cells(const BoardModel& board, int id) {
  return board.kind == BoardKind::apriltag ? apriltag_cells(board.family, id)
                                           : marker_cells(board.dictionary, id);
}

int tag_cells_across(const BoardModel& board) { return tag_cells(board, 0).rows; }

int tag_code_cells(const BoardModel& board) {
  if (board.kind == BoardKind::apriltag && board.family == AprilTagFamily::tagStandard41h12) {
    return apriltag_border_cells(board.family);
  }
  return tag_cells_across(board) - 2;
}

std::string tag_codes_name(const BoardModel& board) {
  return board.kind == BoardKind::apriltag ? fmt::format("AprilTag {}", enum_name(board.family))
                                           : fmt::format("ArUco {}", enum_name(board.dictionary));
}

}  // namespace markerservo
