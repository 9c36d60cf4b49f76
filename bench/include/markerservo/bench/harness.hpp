#pragma once
// The frame benchmark: renders synthetic frames once, then times every contender on the
// same frames on one core, in interleaved rounds, and summarises the times per frame.

#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/bench/contender.hpp"
#include "markerservo/config/config.hpp"

namespace markerservo::bench {

/// Which synthetic frames are timed.
struct FrameSetOptions {
  std::string scenario = "tour";       ///< scenario sampled across its whole length
  std::string lighting = "afternoon";  ///< lighting preset
  std::uint64_t seed = 1;              ///< scenario and renderer seed
  int frames = 30;                     ///< frames in the set [>= 2]
  int clip_length = 5;                 ///< consecutive frames per clip [>= 2]
  double fps = 30.0;                   ///< spacing of the frames inside a clip [1/s]
  int supersample = 2;                 ///< rays per pixel along each axis [1..8]
  bool clutter = true;                 ///< the room behind the board (else a plain wall)
};

/// Frames in clips of consecutive times, the clips spread evenly over the scenario, so that
/// full-frame contenders see varied scenes and tracking sees consecutive frames.
struct FrameSet {
  std::vector<cv::Mat> frames;      ///< 8-bit BGR
  std::vector<bool> first_of_clip;  ///< true where a clip starts
  std::vector<double> times;        ///< scenario time of each frame [s]
  /// The same frames with markers A and C covered by the plate's colour (their truth's
  /// outer squares and a margin) in all but the first frame of each clip.
  std::vector<cv::Mat> lost_pair;
};

/// Renders a frame set at the camera's size, in parallel over frames on OpenCV's threads,
/// calling progress(done, total). Throws Error for bad options (naming the option).
[[nodiscard]] FrameSet render_frame_set(const Config& config, const CameraModel& camera,
                                        const FrameSetOptions& options,
                                        const std::function<void(int, int)>& progress = {});

/// Time per frame of one contender at one size: wall-clock time (steady_clock) and the
/// thread's CPU time, which leaves out the time other processes held the core.
struct EntryResult {
  std::string name;             ///< the contender's name
  std::string what;             ///< what was timed
  int width = 0;                ///< frame width [px]
  int height = 0;               ///< frame height [px]
  double median_ms = 0;         ///< median time per frame [ms]
  double p90_ms = 0;            ///< 90th percentile [ms]
  double mean_ms = 0;           ///< mean [ms]
  double min_ms = 0;            ///< fastest frame [ms]
  double cpu_median_ms = 0;     ///< median CPU time of the thread per frame [ms]
  double cpu_p90_ms = 0;        ///< 90th percentile of the CPU time [ms]
  int samples = 0;              ///< timed calls (frames times repeats)
  double found_per_frame = 0;   ///< mean markers (or tags) found per timed call
  double tracked_fraction = 0;  ///< share of timed calls answered from search windows [0..1]
};

/// Linear-interpolated percentile q in [0, 100] of `values`; 0 for none.
[[nodiscard]] double percentile(std::vector<double> values, double q);

/// Times each contender on every frame of the set, `repeats` rounds. Each round runs every
/// contender over the whole set, in an order rotated from round to round, so that slow
/// periods of the machine are shared alike; before the first round each contender runs the
/// first clip untimed (buffers allocated, caches warm). Clips start with start_clip().
/// Runs on OpenCV's current thread setting (run_bench sets one thread). progress(done,
/// total) counts contender rounds. Precondition: repeats >= 1, the set is not empty.
[[nodiscard]] std::vector<EntryResult> time_contenders(
    std::vector<std::unique_ptr<Contender>>& contenders, const FrameSet& set, int repeats,
    const std::function<void(int, int)>& progress = {});

/// A peer timed on a frame that holds a real tag36h11 tag: did it find the tag?
struct TagCheck {
  std::string name;      ///< the peer's name
  int width = 0;         ///< frame width [px]
  int height = 0;        ///< frame height [px]
  int tag_id = 0;        ///< id of the pasted tag
  int tag_px = 0;        ///< side of the pasted tag with its quiet zone [px]
  bool found = false;    ///< the peer reported the tag's id
  int detections = 0;    ///< tags it reported in all
  double median_ms = 0;  ///< median time on that frame [ms]
  double p90_ms = 0;     ///< 90th percentile [ms]
};

/// Times `peer` `calls` times on `frame` (after one untimed call) and checks its answer
/// for tag `tag_id`. Precondition: calls >= 1.
[[nodiscard]] TagCheck check_tag(Contender& peer, const cv::Mat& frame, int tag_id, int tag_px,
                                 int calls);

/// What `markerservo bench` runs.
struct BenchOptions {
  std::vector<cv::Size> sizes{{640, 480}, {1280, 720}, {1920, 1080}};  ///< frame sizes [px]
  int repeats = 5;            ///< rounds over the frame set [>= 1]
  FrameSetOptions frame_set;  ///< the frames
  bool tag_check = true;      ///< also time the peers on a frame with a real tag, where it fits
  int tag_id = 7;             ///< id of that tag36h11 tag [0..586]
};

/// Where run_bench is, for progress display.
struct BenchProgress {
  cv::Size size;      ///< the frame size being worked on
  std::string stage;  ///< "render", "time" or "tags"
  int done = 0;       ///< steps done in this stage
  int total = 0;      ///< steps in this stage
};

/// The whole benchmark's answer.
struct BenchReport {
  std::string cpu;                   ///< CPU model from /proc/cpuinfo ("unknown" elsewhere)
  int threads = 1;                   ///< OpenCV threads while timing
  int repeats = 0;                   ///< rounds per size
  FrameSetOptions frame_set;         ///< the frames timed
  std::vector<EntryResult> entries;  ///< per size, per contender, in standard order
  std::vector<TagCheck> tag_checks;  ///< per size, aruco then apriltag
};

/// Runs the benchmark: for each size renders the frame set (on all OpenCV threads), then
/// with cv::setNumThreads(1) times the standard contenders and the tag check; restores the
/// thread setting at the end. Throws Error for bad options, and what make_detector throws.
[[nodiscard]] BenchReport run_bench(const Config& config, const BenchOptions& options,
                                    const std::function<void(const BenchProgress&)>& progress = {});

/// Median of entry `a` divided by median of entry `b` at `size`; 0 when either is missing
/// or b's median is 0.
[[nodiscard]] double median_ratio(const BenchReport& report, cv::Size size, const std::string& a,
                                  const std::string& b);

/// The entry called `name` at `size`, or nullptr.
[[nodiscard]] const EntryResult* find_entry(const BenchReport& report, cv::Size size,
                                            const std::string& name);

/// The CPU model from /proc/cpuinfo, "unknown" when it cannot be read.
[[nodiscard]] std::string cpu_model();

}  // namespace markerservo::bench
