#pragma once
// What the frame benchmark times: the project's detectors and their peers, each behind one
// interface so that the harness treats them alike.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"

namespace markerservo::bench {

/// What one call of a contender found in a frame.
struct Outcome {
  int found = 0;         ///< markers found (detectors) or tags found (peers)
  bool tracked = false;  ///< the detector used its search windows, no full-frame search
  std::vector<int> ids;  ///< ids of the tags found (peers only)
};

/// How a contender appears in the report and which frames count.
struct ContenderInfo {
  std::string name;  ///< short name in the report, e.g. "fast_full"
  std::string what;  ///< one line saying what is timed
  /// False for a tracking detector: the first frame of each clip is a full-frame search that
  /// primes the tracker, so it is run but not timed.
  bool time_first_of_clip = true;
  /// True to be fed the frames with a lost pair (FrameSet::lost_pair) instead.
  bool lost_pair = false;
};

/// One thing timed per frame. Not thread-safe: a contender keeps its buffers between calls,
/// as a detector in a video loop does.
class Contender {
 public:
  explicit Contender(ContenderInfo info) : info_(std::move(info)) {}
  virtual ~Contender() = default;
  Contender(const Contender&) = delete;
  Contender& operator=(const Contender&) = delete;

  [[nodiscard]] const ContenderInfo& info() const { return info_; }

  /// Called before the first frame of each clip of consecutive frames: forget the past.
  virtual void start_clip() {}

  /// Processes one 8-bit BGR frame, the work that is timed.
  [[nodiscard]] virtual Outcome run(const cv::Mat& bgr) = 0;

 private:
  ContenderInfo info_;
};

/// Camera `camera` at another image size with the same field of view and distortion.
/// Precondition: width and height positive.
[[nodiscard]] CameraModel camera_at_size(const CameraModel& camera, int width, int height);

/// The fast detector with tracking off: a full-frame search in every frame ("fast_full").
[[nodiscard]] std::unique_ptr<Contender> make_fast_full(const BoardModel& board,
                                                        const CameraModel& camera);

/// The fast detector with tracking on, fed consecutive frames; only the frames after the
/// first of each clip are timed ("fast_tracking").
[[nodiscard]] std::unique_ptr<Contender> make_fast_tracking(const BoardModel& board,
                                                            const CameraModel& camera);

/// The fast detector with tracking on, fed each clip with markers A and C covered after its
/// first frame: B and D tracked, A and C searched for where the board puts them, the whole
/// frame every fifteenth ("fast_recovery"). Only the frames after the first are timed.
[[nodiscard]] std::unique_ptr<Contender> make_fast_recovery(const BoardModel& board,
                                                            const CameraModel& camera);

/// The thesis's chain, chapter 5.2 ("reference").
[[nodiscard]] std::unique_ptr<Contender> make_reference(const BoardModel& board,
                                                        const CameraModel& camera);

/// One cv::cvtColor(frame, hsv, COLOR_BGR2HSV) ("bgr2hsv"): the yardstick of the targets.
[[nodiscard]] std::unique_ptr<Contender> make_bgr2hsv();

/// OpenCV ArUco (contrib 4.6) cv::aruco::detectMarkers with DICT_APRILTAG_36h11 and default
/// parameters on the grey image; the BGR-to-grey conversion is part of its time ("aruco").
[[nodiscard]] std::unique_ptr<Contender> make_aruco();

/// AprilTag 3 with the tag36h11 family, one thread, quad_decimate 2 (the library's default),
/// on the grey image; the BGR-to-grey conversion is part of its time ("apriltag").
[[nodiscard]] std::unique_ptr<Contender> make_apriltag();

/// Every contender of the benchmark in report order: fast_full, fast_tracking, reference,
/// bgr2hsv, aruco, apriltag. The detectors are built by make_detector for `board` and
/// `camera`; throws what make_detector throws.
[[nodiscard]] std::vector<std::unique_ptr<Contender>> standard_contenders(
    const BoardModel& board, const CameraModel& camera);

/// A copy of `frame` with tag `id` of the tag36h11 family (drawn by cv::aruco::drawMarker
/// from DICT_APRILTAG_36h11) pasted at `top_left`: `cell_px` pixels per bit, with a white
/// quiet zone of two bits around the black border, so 12 * cell_px pixels in all (ArUco
/// misses a tag with a one-bit quiet zone; AprilTag finds both).
/// Precondition: the tag lies inside the frame; frame is 8-bit BGR.
[[nodiscard]] cv::Mat with_tag36h11(const cv::Mat& frame, int id, int cell_px, cv::Point top_left);

}  // namespace markerservo::bench
