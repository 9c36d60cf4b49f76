#pragma once

#include <array>
#include <opencv2/core.hpp>

#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// libapriltag's tag families an apriltag board may use, by libapriltag's own names. The
/// codes, their number and their drawing come from libapriltag, never from a table here.
enum class AprilTagFamily { tag36h11, tagStandard41h12 };

constexpr std::array<EnumName<AprilTagFamily>, 2> enum_names(AprilTagFamily) {
  return {{{AprilTagFamily::tag36h11, "tag36h11"},
           {AprilTagFamily::tagStandard41h12, "tagStandard41h12"}}};
}
static_assert(enum_names_valid<AprilTagFamily>());

/// How many codes the family holds [-] (tag36h11: 587, tagStandard41h12: 2115).
[[nodiscard]] int apriltag_family_size(AprilTagFamily family);

/// The tag `id` of the family as libapriltag draws it (apriltag_to_image) without its white
/// quiet zone: tag36h11 8 x 8 cells (the black border and the 6 x 6 data cells inside it),
/// tagStandard41h12 9 x 9 cells (its outer ring of data cells, the black ring, the white ring
/// and the 3 x 3 data cells). CV_8UC1, 0 for ink and 255 for paper, row 0 at the top of the
/// printed tag. Precondition: 0 <= id < apriltag_family_size(family).
[[nodiscard]] cv::Mat apriltag_cells(AprilTagFamily family, int id);

/// The cells across the square whose edges libapriltag finds (its `width_at_border`): the
/// black border's outside for tag36h11 (8), the white square inside the black ring for
/// tagStandard41h12 (5).
[[nodiscard]] int apriltag_border_cells(AprilTagFamily family);

}  // namespace markerservo
