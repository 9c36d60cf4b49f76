#include "markerservo/bench/harness.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/core/error.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/lighting.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo::bench {
namespace {

void check_frame_set_options(const FrameSetOptions& o) {
  if (o.frames < 2) {
    throw Error(fmt::format("--frames = {}: must be at least 2", o.frames));
  }
  if (o.clip_length < 2) {
    throw Error(fmt::format("clip_length = {}: must be at least 2", o.clip_length));
  }
  if (!(o.fps > 0 && o.fps <= 1000)) {
    throw Error(fmt::format("fps = {}: must be a number in (0, 1000]", o.fps));
  }
  if (o.supersample < 1 || o.supersample > 8) {
    throw Error(fmt::format("supersample = {}: must be an integer in [1, 8]", o.supersample));
  }
}

// CPU time of the calling thread [ms]: what a call costs on its core, without the time the
// thread waited while other processes ran.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Restores OpenCV's thread count when the benchmark ends, however it ends.
class ThreadSetting {
 public:
  ThreadSetting() : saved_(cv::getNumThreads()) {}
  ~ThreadSetting() { cv::setNumThreads(saved_); }
  ThreadSetting(const ThreadSetting&) = delete;
  ThreadSetting& operator=(const ThreadSetting&) = delete;

 private:
  int saved_;
};

/// The frames a contender is fed.
const std::vector<cv::Mat>& frames_for(const Contender& c, const FrameSet& set) {
  return c.info().lost_pair && set.lost_pair.size() == set.frames.size() ? set.lost_pair
                                                                         : set.frames;
}

}  // namespace

FrameSet render_frame_set(const Config& config, const CameraModel& camera,
                          const FrameSetOptions& options,
                          const std::function<void(int, int)>& progress) {
  check_frame_set_options(options);
  const Scenario scenario(options.scenario, options.seed);
  const Lighting lighting = lighting_preset(options.lighting);
  RenderOptions render;
  render.supersample = options.supersample;
  render.background.clutter = options.clutter;
  const SceneRenderer renderer(camera, config.board, lighting, render, options.seed);

  const int n = options.frames;
  const int clips = (n + options.clip_length - 1) / options.clip_length;
  // Clip starts spread evenly over the scenario, each clip's frames 1/fps apart.
  const double clip_span = (options.clip_length - 1) / options.fps;
  const double spacing = std::max(0.0, scenario.duration() - clip_span) / clips;
  FrameSet set;
  set.frames.resize(static_cast<std::size_t>(n));
  std::vector<std::vector<SceneState>> shutters(static_cast<std::size_t>(n));
  std::vector<FrameTruth> truths(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const int clip = i / options.clip_length;
    const int k = i % options.clip_length;
    const double t = (clip + 0.5) * spacing + k / options.fps;
    set.times.push_back(t);
    set.first_of_clip.push_back(k == 0);
    double blur = 0;
    shutters[static_cast<std::size_t>(i)] =
        shutter_states(scenario, camera, config.board, t, lighting.exposure_time, blur);
    truths[static_cast<std::size_t>(i)] = compute_truth(camera, config.board, scenario.at(t),
                                                        scenario.at(0).T_camera_board, i, t, blur);
  }
  const int batch = std::max(1, 2 * cv::getNumThreads());
  for (int first = 0; first < n; first += batch) {
    const int count = std::min(batch, n - first);
    cv::parallel_for_(cv::Range(first, first + count), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        const auto u = static_cast<std::size_t>(i);
        set.frames[u] = renderer.render(shutters[u], static_cast<std::uint64_t>(i));
      }
    });
    if (progress) progress(first + count, n);
  }
  const Rgb& p = config.board.plate;
  for (int i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    cv::Mat covered = set.frames[u].clone();
    if (!set.first_of_clip[u]) {
      // The outer square's diagonal and its blur, at the board's depth.
      const double outer_px =
          camera.fx * config.board.outer_size / truths[u].T_camera_board.translation().z();
      const int radius = static_cast<int>(std::ceil(outer_px + truths[u].blur_px)) + 2;
      for (const std::size_t k : {std::size_t{0}, std::size_t{2}}) {
        const Eigen::Vector2d& uv = truths[u].markers[k].uv;
        cv::circle(covered, cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())), radius,
                   cv::Scalar(p.b, p.g, p.r), cv::FILLED);
      }
    }
    set.lost_pair.push_back(covered);
  }
  return set;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 100.0) / 100.0 * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double f = pos - static_cast<double>(lo);
  return values[lo] + f * (values[hi] - values[lo]);
}

std::vector<EntryResult> time_contenders(std::vector<std::unique_ptr<Contender>>& contenders,
                                         const FrameSet& set, int repeats,
                                         const std::function<void(int, int)>& progress) {
  if (repeats < 1) throw Error(fmt::format("--repeat = {}: must be at least 1", repeats));
  if (set.frames.empty()) throw Error("bench: the frame set is empty");
  using Clock = std::chrono::steady_clock;
  const std::size_t n = set.frames.size();
  const std::size_t m = contenders.size();

  // Warm-up: the first clip, untimed.
  for (const auto& c : contenders) {
    for (std::size_t i = 0; i < n && (i == 0 || !set.first_of_clip[i]); ++i) {
      if (set.first_of_clip[i]) c->start_clip();
      static_cast<void>(c->run(frames_for(*c, set)[i]));
    }
  }

  std::vector<std::vector<double>> ms(m);
  std::vector<std::vector<double>> cpu_ms(m);
  std::vector<long> found(m, 0);
  std::vector<long> tracked(m, 0);
  const int total = repeats * static_cast<int>(m);
  int done = 0;
  for (int round = 0; round < repeats; ++round) {
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t ci = (j + static_cast<std::size_t>(round)) % m;
      Contender& c = *contenders[ci];
      const bool time_first = c.info().time_first_of_clip;
      for (std::size_t i = 0; i < n; ++i) {
        if (set.first_of_clip[i]) c.start_clip();
        const double c0 = thread_cpu_ms();
        const Clock::time_point t0 = Clock::now();
        const Outcome out = c.run(frames_for(c, set)[i]);
        const Clock::time_point t1 = Clock::now();
        const double c1 = thread_cpu_ms();
        if (set.first_of_clip[i] && !time_first) continue;
        ms[ci].push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
        cpu_ms[ci].push_back(c1 - c0);
        found[ci] += out.found;
        tracked[ci] += out.tracked ? 1 : 0;
      }
      if (progress) progress(++done, total);
    }
  }

  std::vector<EntryResult> results;
  for (std::size_t ci = 0; ci < m; ++ci) {
    EntryResult e;
    e.name = contenders[ci]->info().name;
    e.what = contenders[ci]->info().what;
    e.width = set.frames.front().cols;
    e.height = set.frames.front().rows;
    const std::vector<double>& t = ms[ci];
    e.samples = static_cast<int>(t.size());
    if (!t.empty()) {
      e.median_ms = percentile(t, 50);
      e.p90_ms = percentile(t, 90);
      e.cpu_median_ms = percentile(cpu_ms[ci], 50);
      e.cpu_p90_ms = percentile(cpu_ms[ci], 90);
      e.mean_ms = std::accumulate(t.begin(), t.end(), 0.0) / static_cast<double>(t.size());
      e.min_ms = *std::min_element(t.begin(), t.end());
      e.found_per_frame = static_cast<double>(found[ci]) / static_cast<double>(t.size());
      e.tracked_fraction = static_cast<double>(tracked[ci]) / static_cast<double>(t.size());
    }
    results.push_back(e);
  }
  return results;
}

TagCheck check_tag(Contender& peer, const cv::Mat& frame, int tag_id, int tag_px, int calls) {
  if (calls < 1) throw Error(fmt::format("bench: tag check calls = {}: must be at least 1", calls));
  using Clock = std::chrono::steady_clock;
  TagCheck check;
  check.name = peer.info().name;
  check.width = frame.cols;
  check.height = frame.rows;
  check.tag_id = tag_id;
  check.tag_px = tag_px;
  peer.start_clip();
  const Outcome first = peer.run(frame);
  check.found = std::find(first.ids.begin(), first.ids.end(), tag_id) != first.ids.end();
  check.detections = first.found;
  std::vector<double> ms;
  for (int k = 0; k < calls; ++k) {
    const Clock::time_point t0 = Clock::now();
    static_cast<void>(peer.run(frame));
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  check.median_ms = percentile(ms, 50);
  check.p90_ms = percentile(ms, 90);
  return check;
}

BenchReport run_bench(const Config& config, const BenchOptions& options,
                      const std::function<void(const BenchProgress&)>& progress) {
  if (options.sizes.empty()) throw Error("--sizes: at least one size is needed");
  for (const cv::Size& s : options.sizes) {
    if (s.width < 16 || s.height < 16 || s.width > 8192 || s.height > 8192) {
      throw Error(
          fmt::format("--sizes: {}x{}: each side must be in [16, 8192]", s.width, s.height));
    }
  }
  if (options.repeats < 1) {
    throw Error(fmt::format("--repeat = {}: must be at least 1", options.repeats));
  }
  if (options.tag_id < 0 || options.tag_id > 586) {
    throw Error(fmt::format("tag_id = {}: must be in [0, 586] (tag36h11)", options.tag_id));
  }
  check_frame_set_options(options.frame_set);
  static_cast<void>(Scenario(options.frame_set.scenario, options.frame_set.seed));
  static_cast<void>(lighting_preset(options.frame_set.lighting));

  const ThreadSetting restore;
  BenchReport report;
  report.cpu = cpu_model();
  report.threads = 1;
  report.repeats = options.repeats;
  report.frame_set = options.frame_set;
  const auto tell = [&](cv::Size size, const char* stage, int done, int total) {
    if (progress) progress({size, stage, done, total});
  };

  for (const cv::Size& size : options.sizes) {
    const CameraModel camera = camera_at_size(config.camera, size.width, size.height);
    cv::setNumThreads(-1);  // all cores for rendering, which is not timed
    const FrameSet set = render_frame_set(config, camera, options.frame_set,
                                          [&](int d, int t) { tell(size, "render", d, t); });
    std::vector<std::unique_ptr<Contender>> contenders = standard_contenders(config.board, camera);
    cv::setNumThreads(1);
    std::vector<EntryResult> entries = time_contenders(
        contenders, set, options.repeats, [&](int d, int t) { tell(size, "time", d, t); });
    report.entries.insert(report.entries.end(), entries.begin(), entries.end());

    // A tag (with its quiet zone) 30 % of the image high, near the top-left corner, away
    // from the board at home; left out where the image is too small to hold it.
    const int cell = std::max(2, size.height / 40);
    const cv::Point at(size.width / 20, size.height / 20);
    const bool tag_fits = at.x + 12 * cell <= size.width && at.y + 12 * cell <= size.height;
    if (options.tag_check && tag_fits) {
      const cv::Mat tagged = with_tag36h11(set.frames.front(), options.tag_id, cell, at);
      const int calls = std::max(3, options.repeats);
      int k = 0;
      for (const auto& c : contenders) {
        if (c->info().name != "aruco" && c->info().name != "apriltag") continue;
        tell(size, "tags", k++, 2);
        report.tag_checks.push_back(check_tag(*c, tagged, options.tag_id, 12 * cell, calls));
      }
      tell(size, "tags", k, 2);
    }
  }
  return report;
}

const EntryResult* find_entry(const BenchReport& report, cv::Size size, const std::string& name) {
  for (const EntryResult& e : report.entries) {
    if (e.width == size.width && e.height == size.height && e.name == name) return &e;
  }
  return nullptr;
}

double median_ratio(const BenchReport& report, cv::Size size, const std::string& a,
                    const std::string& b) {
  const EntryResult* ea = find_entry(report, size, a);
  const EntryResult* eb = find_entry(report, size, b);
  if (ea == nullptr || eb == nullptr || !(eb->median_ms > 0)) return 0.0;
  return ea->median_ms / eb->median_ms;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const std::size_t colon = line.find(':');
      if (colon == std::string::npos) break;
      const std::size_t start = line.find_first_not_of(" \t", colon + 1);
      return start == std::string::npos ? "unknown" : line.substr(start);
    }
  }
  return "unknown";
}

}  // namespace markerservo::bench
