// `markerservo bench`: times the detectors and their peers per frame on one core.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/bench/harness.hpp"
#include "markerservo/bench/latency_bench.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo::cli {
namespace {

struct BenchArgs {
  std::string config;
  std::string json;
  int frames = 30;
  int repeat = 5;
  std::string sizes = "640x480,1280x720,1920x1080";
  std::string scenario = "tour";
  std::string lighting = "afternoon";
  bool quick = false;
  bool latency = false;
  double seconds = 10;
  std::string rates = "30,60";
};

std::vector<double> parse_rates(const std::string& text) {
  std::vector<double> rates;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    double fps = 0;
    char extra = 0;
    if (std::sscanf(item.c_str(), "%lf%c", &fps, &extra) != 1 || !(fps > 0 && fps <= 1000)) {
      throw Error(
          fmt::format("--rates = \"{}\": \"{}\" must be a frame rate in (0, 1000] fps, e.g. 30,60",
                      text, item));
    }
    rates.push_back(fps);
  }
  if (rates.empty()) throw Error(fmt::format("--rates = \"{}\": give at least one rate", text));
  return rates;
}

std::vector<cv::Size> parse_sizes(const std::string& text) {
  std::vector<cv::Size> sizes;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    int w = 0;
    int h = 0;
    char x = 0;
    char extra = 0;
    if (std::sscanf(item.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 ||
        h < 16 || w > 8192 || h > 8192) {
      throw Error(fmt::format(
          "--sizes = \"{}\": \"{}\" must be WIDTHxHEIGHT, each in [16, 8192], e.g. 1280x720", text,
          item));
    }
    sizes.emplace_back(w, h);
  }
  if (sizes.empty()) {
    throw Error(fmt::format("--sizes = \"{}\": give at least one WIDTHxHEIGHT", text));
  }
  return sizes;
}

std::string size_text(int w, int h) { return fmt::format("{}x{}", w, h); }

/// Writes the report into `out`, the --json file opened at the start, and closes it.
void write_json(std::ofstream& out, const std::string& path, const nlohmann::ordered_json& j) {
  out << j.dump(2) << '\n';
  out.close();
  if (!out) throw std::runtime_error(fmt::format("--json = {}: cannot write this file", path));
  fmt::print("\nbench: json   {}\n", path);
}

nlohmann::ordered_json to_json(const bench::BenchReport& r) {
  nlohmann::ordered_json entries = nlohmann::ordered_json::array();
  const int frames = r.frame_set.frames;
  for (const bench::EntryResult& e : r.entries) {
    const cv::Size size(e.width, e.height);
    nlohmann::ordered_json j = {{"name", e.name},
                                {"width", e.width},
                                {"height", e.height},
                                {"median_ms", e.median_ms},
                                {"p90_ms", e.p90_ms},
                                {"mean_ms", e.mean_ms},
                                {"min_ms", e.min_ms},
                                {"cpu_median_ms", e.cpu_median_ms},
                                {"cpu_p90_ms", e.cpu_p90_ms},
                                {"samples", e.samples},
                                {"frames", frames},
                                {"repeats", r.repeats},
                                {"threads", r.threads},
                                {"cpu", r.cpu},
                                {"what", e.what},
                                {"found_per_frame", e.found_per_frame},
                                {"tracked_fraction", e.tracked_fraction},
                                {"scenario", r.frame_set.scenario},
                                {"lighting", r.frame_set.lighting}};
    const double vs_fast = bench::median_ratio(r, size, e.name, "fast_full");
    if (vs_fast > 0) j["ratio_to_fast_full"] = vs_fast;
    const double vs_hsv = bench::median_ratio(r, size, e.name, "bgr2hsv");
    if (vs_hsv > 0) j["ratio_to_bgr2hsv"] = vs_hsv;
    entries.push_back(j);
  }
  for (const bench::TagCheck& c : r.tag_checks) {
    entries.push_back({{"name", c.name + "_tag36h11"},
                       {"width", c.width},
                       {"height", c.height},
                       {"median_ms", c.median_ms},
                       {"p90_ms", c.p90_ms},
                       {"threads", r.threads},
                       {"cpu", r.cpu},
                       {"what", fmt::format("{} on the first frame with a tag36h11 tag (id {}, "
                                            "{} px) pasted in: the peer's sanity check",
                                            c.name, c.tag_id, c.tag_px)},
                       {"tag_id", c.tag_id},
                       {"tag_px", c.tag_px},
                       {"tag_found", c.found},
                       {"detections", c.detections}});
  }
  return entries;
}

std::string verdict(bool ok) { return ok ? "met" : "NOT met"; }

void print_report(const bench::BenchReport& r, const std::vector<cv::Size>& sizes) {
  fmt::print("bench: one thread (cv::setNumThreads(1)) on {}\n", r.cpu);
  fmt::print(
      "bench: {} frames of scenario \"{}\" under {} light with clutter, in clips of {} "
      "consecutive frames spread over the scenario; {} interleaved rounds per size\n",
      r.frame_set.frames, r.frame_set.scenario, r.frame_set.lighting, r.frame_set.clip_length,
      r.repeats);
  fmt::print(
      "bench: aruco and apriltag times include the BGR-to-grey conversion; "
      "fast_tracking and fast_recovery leave out the first frame of each clip; fast_recovery "
      "gets the frames with markers A and C covered after it\n\n");
  fmt::print("{:<11}{:<15}{:>11}{:>10}{:>12}{:>12}  {}\n", "size", "entry", "median ms", "p90 ms",
             "cpu med ms", "/fast_full", "found per frame");
  for (const cv::Size& s : sizes) {
    bool first = true;
    for (const bench::EntryResult& e : r.entries) {
      if (e.width != s.width || e.height != s.height) continue;
      const double ratio = bench::median_ratio(r, s, e.name, "fast_full");
      std::string note;
      if (e.name == "fast_full" || e.name == "fast_tracking" || e.name == "fast_recovery" ||
          e.name == "reference") {
        note = fmt::format("{:.2f} markers", e.found_per_frame);
      } else if (e.name == "aruco" || e.name == "apriltag") {
        note = fmt::format("{:.2f} tags", e.found_per_frame);
      }
      if (e.name == "fast_tracking" || e.name == "fast_recovery") {
        note += fmt::format(", {:.0f} % tracked", 100.0 * e.tracked_fraction);
      }
      fmt::print("{:<11}{:<15}{:>11.3f}{:>10.3f}{:>12.3f}{:>12}  {}\n",
                 first ? size_text(s.width, s.height) : "", e.name, e.median_ms, e.p90_ms,
                 e.cpu_median_ms, ratio > 0 ? fmt::format("{:.2f}", ratio) : "-", note);
      first = false;
    }
  }

  double worst = 0;
  for (const bench::EntryResult& e : r.entries) {
    if (e.cpu_median_ms > 0) worst = std::max(worst, e.median_ms / e.cpu_median_ms - 1);
  }
  if (worst > 0.1) {
    fmt::print(
        "\nbench: the machine was busy: a wall-clock median exceeds its CPU-time median "
        "by {:.0f} %; the CPU times are the cost on one core\n",
        100 * worst);
  }

  fmt::print("\ntargets (PRODUCT.md, wall-clock medians):\n");
  for (const cv::Size& s : sizes) {
    const bench::EntryResult* fast = bench::find_entry(r, s, "fast_full");
    const bench::EntryResult* track = bench::find_entry(r, s, "fast_tracking");
    if (fast == nullptr || track == nullptr) continue;
    const double hsv = bench::median_ratio(r, s, "fast_full", "bgr2hsv");
    const double aruco = bench::median_ratio(r, s, "aruco", "fast_full");
    const double april = bench::median_ratio(r, s, "apriltag", "fast_full");
    std::string line = fmt::format("  {:<10} ", size_text(s.width, s.height));
    if (s == cv::Size(640, 480)) {
      line += fmt::format("full {:.3f} ms (<= 0.35: {}), ", fast->median_ms,
                          verdict(fast->median_ms <= 0.35));
    }
    line += fmt::format(
        "full / bgr2hsv {:.2f} (about 1), aruco / full {:.1f} (> 8: {}), "
        "apriltag / full {:.1f} (> 8: {}), tracking {:.3f} ms (<= 0.05: {})",
        hsv, aruco, verdict(aruco > 8), april, verdict(april > 8), track->median_ms,
        verdict(track->median_ms <= 0.05));
    if (const bench::EntryResult* lost = bench::find_entry(r, s, "fast_recovery")) {
      line += fmt::format(", with a lost pair {:.3f} ms ({:.2f} bgr2hsv)", lost->median_ms,
                          bench::median_ratio(r, s, "fast_recovery", "bgr2hsv"));
    }
    fmt::print("{}\n", line);
  }

  if (!r.tag_checks.empty()) {
    fmt::print("\npeer check: a tag36h11 tag (id {}) pasted into the first frame of each size:\n",
               r.tag_checks.front().tag_id);
    for (const cv::Size& s : sizes) {
      std::vector<std::string> parts;
      for (const bench::TagCheck& c : r.tag_checks) {
        if (c.width != s.width || c.height != s.height) continue;
        parts.push_back(fmt::format("{} {} ({} px tag, {} detections, {:.2f} ms)", c.name,
                                    c.found ? "found it" : "DID NOT find it", c.tag_px,
                                    c.detections, c.median_ms));
      }
      if (parts.empty()) parts.emplace_back("left out: the image is too small for the tag");
      fmt::print("  {:<10} {}\n", size_text(s.width, s.height), fmt::join(parts, "; "));
    }
  }
}

std::string stage_ms(const LatencySummary& s) {
  return fmt::format("{:>8.2f}{:>8.2f}{:>8.2f}", s.median_ms, s.p95_ms, s.max_ms);
}

void print_latency_report(const bench::LatencyBenchReport& r) {
  const bench::LatencyBenchOptions& o = r.options;
  fmt::print("bench --latency on {}, OpenCV threads {}\n", r.cpu, r.opencv_threads);
  fmt::print(
      "bench: {} consecutive frames of scenario \"{}\" under {} light, {}x{}, rendered once and "
      "played back and forth in real time for {:g} s per rate; each frame's capture time is "
      "when it is due\n",
      o.clip_frames, o.scenario, o.lighting, o.size.width, o.size.height, o.seconds);
  fmt::print(
      "bench: the fast detector with tracking, the configured control law, a ControlLoop at "
      "{:g} Hz with the dead-man held, its sink {} (a loopback receiver)\n\n",
      r.control_hz, r.sink);
  fmt::print("{:<8}{:>8}{:>12}   {:<33}{:<24}\n", "rate", "frames", "superseded",
             "capture->command ms", "capture->sent ms");
  fmt::print("{:<28}   {:>8}{:>8}{:>8}         {:>8}{:>8}{:>8}\n", "", "median", "p95", "max",
             "median", "p95", "max");
  for (const bench::LatencyRateResult& x : r.rates) {
    fmt::print("{:<8}{:>8}{:>12}   {}         {}\n", fmt::format("{:g} fps", x.fps), x.frames,
               x.superseded, stage_ms(x.to_command), stage_ms(x.to_sent));
  }
  fmt::print("\nbreakdown, median / p95 / max [ms]:\n");
  fmt::print("{:<8}{:<26}{:<26}{:<26}{:<26}{:<26}\n", "rate", "  frame wait", "  detection",
             "  control law", "  wait for the tick", "  send (per command)");
  for (const bench::LatencyRateResult& x : r.rates) {
    fmt::print("{:<8}{}  {}  {}  {}  {}\n", fmt::format("{:g} fps", x.fps), stage_ms(x.frame_wait),
               stage_ms(x.detection), stage_ms(x.control_law), stage_ms(x.tick_wait),
               stage_ms(x.send));
  }
  fmt::print("\n");
  for (const bench::LatencyRateResult& x : r.rates) {
    fmt::print(
        "bench: {:g} fps: armed in {} of {} frames, a command from {}; the receiver read {} "
        "datagrams\n",
        x.fps, x.armed_frames, x.frames, x.commands, x.received);
  }
}

nlohmann::ordered_json summary_json(const LatencySummary& s) {
  return {
      {"median_ms", s.median_ms}, {"p95_ms", s.p95_ms}, {"max_ms", s.max_ms}, {"count", s.count}};
}

nlohmann::ordered_json to_json(const bench::LatencyBenchReport& r) {
  nlohmann::ordered_json rates = nlohmann::ordered_json::array();
  for (const bench::LatencyRateResult& x : r.rates) {
    rates.push_back({{"fps", x.fps},
                     {"frames", x.frames},
                     {"superseded", x.superseded},
                     {"capture_to_command", summary_json(x.to_command)},
                     {"capture_to_sent", summary_json(x.to_sent)},
                     {"frame_wait", summary_json(x.frame_wait)},
                     {"detection", summary_json(x.detection)},
                     {"control_law", summary_json(x.control_law)},
                     {"tick_wait", summary_json(x.tick_wait)},
                     {"send", summary_json(x.send)},
                     {"armed_frames", x.armed_frames},
                     {"commands", x.commands},
                     {"received", x.received}});
  }
  const bench::LatencyBenchOptions& o = r.options;
  return {{"cpu", r.cpu},
          {"opencv_threads", r.opencv_threads},
          {"sink", r.sink},
          {"control_hz", r.control_hz},
          {"width", o.size.width},
          {"height", o.size.height},
          {"scenario", o.scenario},
          {"lighting", o.lighting},
          {"clip_frames", o.clip_frames},
          {"seconds", o.seconds},
          {"rates", rates}};
}

/// `bench --latency`: the latency of the whole chain on a paced source.
int run_latency(const BenchArgs& a, bool sizes_given, bool frames_given) {
  const Config config = config_or_default(a.config);
  bench::LatencyBenchOptions o;
  o.rates_fps = parse_rates(a.rates);
  o.seconds = a.seconds;
  o.scenario = a.scenario;
  o.lighting = a.lighting;
  if (sizes_given) {
    const std::vector<cv::Size> sizes = parse_sizes(a.sizes);
    if (sizes.size() != 1) {
      throw Error(fmt::format("--sizes = \"{}\": --latency runs one size, e.g. 640x480", a.sizes));
    }
    o.size = sizes.front();
  }
  if (frames_given) o.clip_frames = a.frames;
  std::ofstream out;
  if (!a.json.empty()) {
    out.open(a.json);
    if (!out) throw std::runtime_error(fmt::format("--json = {}: cannot write this file", a.json));
  }
  const bool tty = isatty(fileno(stderr)) != 0;
  auto progress = [tty](const bench::LatencyBenchProgress& p) {
    const std::string what = p.stage == "render"
                                 ? fmt::format("bench: render {}/{}", p.done, p.total)
                                 : fmt::format("bench: {:g} fps: {}/{} s", p.fps, p.done, p.total);
    if (tty) {
      fmt::print(stderr, "\r{:<60}", what);
    } else if (p.done == p.total) {
      fmt::print(stderr, "{}\n", what);
    }
  };
  const bench::LatencyBenchReport report = bench::run_latency_bench(config, o, progress);
  if (tty) fmt::print(stderr, "\r{:<60}\r", "");
  print_latency_report(report);
  if (!a.json.empty()) write_json(out, a.json, to_json(report));
  return 0;
}

int run_bench(const BenchArgs& a, bool frames_given, bool repeat_given) {
  const Config config = config_or_default(a.config);
  bench::BenchOptions o;
  o.sizes = parse_sizes(a.sizes);
  o.frame_set.scenario = a.scenario;
  o.frame_set.lighting = a.lighting;
  o.frame_set.frames = a.frames;
  o.repeats = a.repeat;
  if (a.quick) {
    if (!frames_given) o.frame_set.frames = 10;
    if (!repeat_given) o.repeats = 2;
    o.frame_set.supersample = 1;
  }

  const bool tty = isatty(fileno(stderr)) != 0;
  auto progress = [tty](const bench::BenchProgress& p) {
    const std::string what = fmt::format(
        "bench: {} {}: {}/{}", size_text(p.size.width, p.size.height), p.stage, p.done, p.total);
    if (tty) {
      fmt::print(stderr, "\r{:<60}", what);
    } else if (p.done == p.total) {
      fmt::print(stderr, "{}\n", what);
    }
  };
  // Opened first, so that a path that cannot be written fails before the long run.
  std::ofstream out;
  if (!a.json.empty()) {
    out.open(a.json);
    if (!out) throw std::runtime_error(fmt::format("--json = {}: cannot write this file", a.json));
  }
  const bench::BenchReport report = bench::run_bench(config, o, progress);
  if (tty) fmt::print(stderr, "\r{:<60}\r", "");

  print_report(report, o.sizes);
  if (!a.json.empty()) write_json(out, a.json, to_json(report));
  return 0;
}

}  // namespace

Action add_bench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* sub = app.add_subcommand(
      "bench",
      "Time per frame (median and 90th percentile) on one core, side by side on the same "
      "synthetic frames: the fast detector with full-frame search (fast_full) and with "
      "tracking (fast_tracking), with tracking while two markers are lost (fast_recovery), the "
      "thesis's chain (reference), one BGR-to-HSV conversion "
      "(bgr2hsv), OpenCV ArUco (aruco) and AprilTag 3 (apriltag), at each size.");
  sub->add_option("--config", args->config,
                  "configuration file: board and colours (default: built-in)");
  sub->add_option("--json", args->json, "write the figures as a JSON array to this file");
  CLI::Option* frames = require_integer(
      sub->add_option("--frames", args->frames, "frames per size, in clips of 5 consecutive frames")
          ->capture_default_str(),
      2, 100000);
  CLI::Option* repeat = require_integer(
      sub->add_option("--repeat", args->repeat, "rounds over the frames per contender")
          ->capture_default_str(),
      1, 100000);
  sub->add_option("--sizes", args->sizes, "comma-separated WIDTHxHEIGHT list")
      ->capture_default_str();
  sub->add_option("--scenario", args->scenario,
                  "scenario the frames are sampled from (see synth --list)")
      ->capture_default_str();
  sub->add_option("--lighting", args->lighting, "morning | afternoon | evening | clean")
      ->capture_default_str();
  sub->add_flag("--latency", args->latency,
                "instead: the latency from capture to the command leaving the safety layer and "
                "to the sink's send() returning, on a paced synthetic source at each of --rates "
                "(docs/benchmarks.md, \"Latency\")");
  require_number(sub->add_option("--seconds", args->seconds, "with --latency: seconds per rate")
                     ->capture_default_str(),
                 0.0, 86400.0, true);
  sub->add_option("--rates", args->rates, "with --latency: source frame rates [fps]")
      ->capture_default_str();
  sub->add_flag("--quick", args->quick,
                "a smoke run: 10 frames, 2 rounds (unless --frames or --repeat are given), "
                "frames rendered with one ray per pixel");
  CLI::Option* sizes = sub->get_option("--sizes");
  return [args, frames, repeat, sizes] {
    if (args->latency) return run_latency(*args, sizes->count() > 0, frames->count() > 0);
    return run_bench(*args, frames->count() > 0, repeat->count() > 0);
  };
}

}  // namespace markerservo::cli
