// The detector of AprilTag boards: libapriltag's apriltag_detector_detect, the board's ids.
#include "markerservo/markers/apriltag_detector.hpp"

#include <fmt/format.h>

#include "../core/apriltag_c.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/core/tag_codes.hpp"
#include "tag_detector.hpp"

namespace markerservo {
namespace {

class AprilTagDetector final : public TagDetector {
 public:
  AprilTagDetector(const BoardModel& board, const DetectorOptions& options,
                   AprilTagFamilyPtr family)
      : TagDetector(board, options,
                    {family->width_at_border, tag_cells_across(board), !family->reversed_border,
                     true, kEdgeReach}),
        family_(std::move(family)),
        detector_(apriltag_detector_create()) {
    if (detector_ == nullptr) throw Error("apriltag: libapriltag cannot create a detector");
    apriltag_detector_add_family(detector_, family_.get());
    // Two shared cores: one thread. Full resolution: a tag of 28 px has 3.5 px per cell, too
    // few after decimation; libapriltag's own edge refinement stays on.
    detector_->nthreads = 1;
    detector_->quad_decimate = 1.0f;
    detector_->quad_sigma = 0.0f;
    detector_->refine_edges = true;
  }
  ~AprilTagDetector() override { apriltag_detector_destroy(detector_); }
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

 private:
  std::vector<TagSighting> find_tags(const cv::Mat& grey) override {
    // libapriltag reads the image through its stride; a window of the frame is a view.
    image_u8_t image{grey.cols, grey.rows, static_cast<std::int32_t>(grey.step[0]), grey.data};
    zarray_t* found = apriltag_detector_detect(detector_, &image);
    std::vector<TagSighting> tags;
    if (found == nullptr) return tags;
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, i, &d);
      if (d == nullptr) continue;
      // libapriltag's corners wrap counter-clockwise in the image from the printed tag's
      // bottom-left; TagSighting's go clockwise from its top-left. libapriltag puts a pixel's
      // centre at +0.5 (its origin is the top-left pixel's corner), OpenCV at +0.
      TagSighting t{d->id, {}};
      for (const int j : {3, 2, 1, 0}) {
        t.corners.emplace_back(static_cast<float>(d->p[j][0] - 0.5),
                               static_cast<float>(d->p[j][1] - 0.5));
      }
      tags.push_back(std::move(t));
    }
    apriltag_detections_destroy(found);
    return tags;
  }

  // How far either side of an edge its step is measured [cells]: half a cell. At 3.5 px per
  // cell (a tag of 28 px) 0.7 of a cell, the ArUco detector's, left centres 0.1 to 0.2 px
  // off; half a cell keeps them within 0.1 px.
  static constexpr double kEdgeReach = 0.5;

  AprilTagFamilyPtr family_;
  apriltag_detector_t* detector_;
};

}  // namespace

std::unique_ptr<Detector> make_apriltag_detector(const BoardModel& board,
                                                 const DetectorOptions& options) {
  AprilTagFamilyPtr family = make_apriltag_family(board.family);
  check_tag_ids(board, static_cast<int>(family->ncodes));
  return std::make_unique<AprilTagDetector>(board, options, std::move(family));
}

}  // namespace markerservo
