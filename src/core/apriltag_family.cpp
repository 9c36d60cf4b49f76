#include "markerservo/core/apriltag_family.hpp"

#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
#include <fmt/format.h>

#include "apriltag_c.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {

void AprilTagFamilyDestroy::operator()(apriltag_family_t* f) const {
  if (f == nullptr) return;
  switch (family) {
    case AprilTagFamily::tag36h11:
      tag36h11_destroy(f);
      return;
    case AprilTagFamily::tagStandard41h12:
      tagStandard41h12_destroy(f);
      return;
  }
}

AprilTagFamilyPtr make_apriltag_family(AprilTagFamily family) {
  apriltag_family_t* f = nullptr;
  switch (family) {
    case AprilTagFamily::tag36h11:
      f = tag36h11_create();
      break;
    case AprilTagFamily::tagStandard41h12:
      f = tagStandard41h12_create();
      break;
  }
  if (f == nullptr) {
    throw Error(fmt::format("board.family = {}: libapriltag cannot create it", enum_name(family)));
  }
  return AprilTagFamilyPtr(f, AprilTagFamilyDestroy{family});
}

int apriltag_family_size(AprilTagFamily family) {
  return static_cast<int>(make_apriltag_family(family)->ncodes);
}

int apriltag_border_cells(AprilTagFamily family) {
  return make_apriltag_family(family)->width_at_border;
}

cv::Mat apriltag_cells(AprilTagFamily family, int id) {
  const AprilTagFamilyPtr f = make_apriltag_family(family);
  if (id < 0 || static_cast<std::uint32_t>(id) >= f->ncodes) {
    throw Error(
        fmt::format("apriltag {} id {}: must be in [0, {}]", enum_name(family), id, f->ncodes - 1));
  }
  image_u8_t* image = apriltag_to_image(f.get(), static_cast<std::uint32_t>(id));
  if (image == nullptr) {
    throw Error(
        fmt::format("apriltag {} id {}: libapriltag cannot draw it", enum_name(family), id));
  }
  // A normal family's drawing has a white quiet zone of one cell around its black border; a
  // reversed-border family's (tagStandard41h12) ends with its outer ring of data cells.
  const int quiet = f->reversed_border ? 0 : (f->total_width - f->width_at_border) / 2;
  const int n = image->width - 2 * quiet;
  cv::Mat cells(n, n, CV_8UC1);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const std::uint8_t v = image->buf[(r + quiet) * image->stride + c + quiet];
      cells.at<std::uint8_t>(r, c) = v != 0 ? 255 : 0;
    }
  }
  image_u8_destroy(image);
  return cells;
}

}  // namespace markerservo
