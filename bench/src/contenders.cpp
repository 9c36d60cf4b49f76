#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cstdint>
#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/bench/contender.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"

namespace markerservo::bench {
namespace {

class DetectorContender final : public Contender {
 public:
  DetectorContender(ContenderInfo info, std::unique_ptr<Detector> detector)
      : Contender(std::move(info)), detector_(std::move(detector)) {}

  void start_clip() override { detector_->reset(); }

  Outcome run(const cv::Mat& bgr) override {
    const Detection d = detector_->detect(bgr);
    return {d.found(), d.tracked, {}};
  }

 private:
  std::unique_ptr<Detector> detector_;
};

class Bgr2HsvContender final : public Contender {
 public:
  Bgr2HsvContender()
      : Contender({"bgr2hsv", "one cv::cvtColor(frame, hsv, COLOR_BGR2HSV)", true}) {}

  Outcome run(const cv::Mat& bgr) override {
    cv::cvtColor(bgr, hsv_, cv::COLOR_BGR2HSV);
    return {};
  }

 private:
  cv::Mat hsv_;
};

class ArucoContender final : public Contender {
 public:
  ArucoContender()
      : Contender({"aruco",
                   "BGR to grey + cv::aruco::detectMarkers, DICT_APRILTAG_36h11, default "
                   "parameters",
                   true}),
        dictionary_(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11)),
        parameters_(cv::aruco::DetectorParameters::create()) {}

  Outcome run(const cv::Mat& bgr) override {
    cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
    cv::aruco::detectMarkers(grey_, dictionary_, corners_, ids_, parameters_);
    return {static_cast<int>(ids_.size()), false, ids_};
  }

 private:
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> parameters_;
  cv::Mat grey_;
  std::vector<std::vector<cv::Point2f>> corners_;
  std::vector<int> ids_;
};

class AprilTagContender final : public Contender {
 public:
  AprilTagContender()
      : Contender({"apriltag",
                   "BGR to grey + AprilTag 3 apriltag_detector_detect, tag36h11, 1 thread, "
                   "quad_decimate 2",
                   true}),
        family_(tag36h11_create()),
        detector_(apriltag_detector_create()) {
    if (family_ == nullptr || detector_ == nullptr) {
      throw Error("apriltag: cannot create the tag36h11 family or the detector");
    }
    apriltag_detector_add_family(detector_, family_);
    detector_->nthreads = 1;
    detector_->quad_decimate = 2.0f;
  }
  ~AprilTagContender() override {
    apriltag_detector_destroy(detector_);
    tag36h11_destroy(family_);
  }
  AprilTagContender(const AprilTagContender&) = delete;
  AprilTagContender& operator=(const AprilTagContender&) = delete;

  Outcome run(const cv::Mat& bgr) override {
    cv::cvtColor(bgr, grey_, cv::COLOR_BGR2GRAY);
    image_u8_t image{grey_.cols, grey_.rows, static_cast<std::int32_t>(grey_.step[0]), grey_.data};
    zarray_t* detections = apriltag_detector_detect(detector_, &image);
    Outcome out;
    out.found = zarray_size(detections);
    for (int i = 0; i < out.found; ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections, i, &d);
      out.ids.push_back(d->id);
    }
    apriltag_detections_destroy(detections);
    return out;
  }

 private:
  apriltag_family_t* family_;
  apriltag_detector_t* detector_;
  cv::Mat grey_;
};

}  // namespace

CameraModel camera_at_size(const CameraModel& camera, int width, int height) {
  CameraModel c = camera;
  const double su = static_cast<double>(width) / camera.width;
  const double sv = static_cast<double>(height) / camera.height;
  // The horizontal field of view is kept; pixels stay square, so a different aspect ratio
  // shows more or less vertically. Pixel centres scale about the image's outer edge.
  c.fx = camera.fx * su;
  c.fy = camera.fy * su;
  c.cx = (camera.cx + 0.5) * su - 0.5;
  c.cy = (camera.cy + 0.5) * sv - 0.5;
  c.width = width;
  c.height = height;
  return c;
}

std::unique_ptr<Contender> make_fast_full(const BoardModel& board, const CameraModel& camera) {
  return std::make_unique<DetectorContender>(
      ContenderInfo{"fast_full", "fast detector, tracking off: full-frame search every frame",
                    true},
      make_detector(board, camera, DetectorOptions{"fast", false}));
}

std::unique_ptr<Contender> make_fast_tracking(const BoardModel& board, const CameraModel& camera) {
  return std::make_unique<DetectorContender>(
      ContenderInfo{"fast_tracking",
                    "fast detector, tracking on, consecutive frames; first frame of each clip "
                    "not timed",
                    false},
      make_detector(board, camera, DetectorOptions{"fast", true}));
}

std::unique_ptr<Contender> make_fast_recovery(const BoardModel& board, const CameraModel& camera) {
  return std::make_unique<DetectorContender>(
      ContenderInfo{"fast_recovery",
                    "fast detector, tracking on, consecutive frames with markers A and C "
                    "covered after the first of each clip (not timed): the search for a lost "
                    "pair",
                    false, true},
      make_detector(board, camera, DetectorOptions{"fast", true}));
}

std::unique_ptr<Contender> make_reference(const BoardModel& board, const CameraModel& camera) {
  return std::make_unique<DetectorContender>(
      ContenderInfo{"reference", "the thesis's chain (HSV, ranges, smoothing, dilation, contours)",
                    true},
      make_detector(board, camera, DetectorOptions{"reference", false}));
}

std::unique_ptr<Contender> make_bgr2hsv() { return std::make_unique<Bgr2HsvContender>(); }

std::unique_ptr<Contender> make_aruco() { return std::make_unique<ArucoContender>(); }

std::unique_ptr<Contender> make_apriltag() { return std::make_unique<AprilTagContender>(); }

std::vector<std::unique_ptr<Contender>> standard_contenders(const BoardModel& board,
                                                            const CameraModel& camera) {
  std::vector<std::unique_ptr<Contender>> c;
  c.push_back(make_fast_full(board, camera));
  c.push_back(make_fast_tracking(board, camera));
  c.push_back(make_fast_recovery(board, camera));
  c.push_back(make_reference(board, camera));
  c.push_back(make_bgr2hsv());
  c.push_back(make_aruco());
  c.push_back(make_apriltag());
  return c;
}

cv::Mat with_tag36h11(const cv::Mat& frame, int id, int cell_px, cv::Point top_left) {
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_APRILTAG_36h11);
  // tag36h11: 6 x 6 data bits inside a one-bit black border, 8 bits across, then a white
  // quiet zone: ArUco's candidate search needs two bits of it, AprilTag one.
  cv::Mat tag;
  cv::aruco::drawMarker(dictionary, id, 8 * cell_px, tag, 1);
  cv::Mat tag_bgr;
  cv::cvtColor(tag, tag_bgr, cv::COLOR_GRAY2BGR);
  cv::Mat out = frame.clone();
  const cv::Rect quiet(top_left, cv::Size(12 * cell_px, 12 * cell_px));
  out(quiet).setTo(cv::Scalar::all(255));
  tag_bgr.copyTo(out(cv::Rect(top_left + cv::Point(2 * cell_px, 2 * cell_px), tag_bgr.size())));
  return out;
}

}  // namespace markerservo::bench
