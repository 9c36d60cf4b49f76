// `markerservo eval`: the detector against ground truth, as the thesis's figures and a report.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "commands.hpp"
#include "common.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/board_comparison.hpp"
#include "markerservo/eval/detection_csv.hpp"
#include "markerservo/eval/detection_eval.hpp"
#include "markerservo/eval/twist_eval.hpp"
#include "markerservo/sim/closed_loop.hpp"
#include "progress.hpp"

namespace markerservo::cli {
namespace {

struct EvalArgs {
  DetectorArgs detector;
  std::string detections;
  std::string truth;
  std::string report;
  std::string json;
  std::string title;
  EvalOptions options;
  bool closed_loop = false;
  ClosedLoopOptions loop;
  std::string camera{enum_name(ClosedLoopCamera::arm)};
  std::string tcp{enum_name(ClosedLoopTcp::board)};
  std::string axes_source = "mount";
  std::string compare;  ///< --compare: board kinds, comma-separated
};

/// "[z, -x, -y, rz, -rx, -ry]".
std::string axes_text(const AxesSettings& axes) {
  return fmt::format("[{}]", fmt::join(axes.map, ", "));
}

int run_closed_loop_eval(const EvalArgs& a) {
  const Config config = config_or_default(a.detector.config);
  const bool on_arm = a.loop.camera == ClosedLoopCamera::arm;
  fmt::print(stderr, "eval: closed loop, law {}, {} trials, camera {}\n",
             enum_name(config.servo.law), a.loop.trials, to_string(a.loop.camera));
  ProgressLine line("eval", a.loop.trials, "trials");
  const ClosedLoopResult r =
      for_keys({{"--max-offset", "max_offset_m"}, {"--max-angle", "max_angle_deg"}},
               [&] { return run_closed_loop(config, a.loop, [&](int t) { line.update(t + 1); }); });
  line.finish();
  const std::string camera =
      on_arm ? fmt::format("camera on the simulated arm (TCP at the {}, axes {} from the {})",
                           a.loop.tcp == ClosedLoopTcp::board ? "armed board centre" : "flange",
                           axes_text(r.axes), a.loop.config_axes ? "config" : "camera mount")
             : std::string("free-flying camera");
  fmt::print(
      "eval: closed loop, law {} (L at {}, {} depth), gain {} /s, {} ms period, {}: {} of {} "
      "trials converged ({:.2f} %) from offsets up to {} m and {} deg; median {} steps; final "
      "feature error median {:.4f} px, worst converged {:.4f} px (threshold {} px)\n",
      enum_name(config.servo.law), enum_name(config.servo.interaction),
      enum_name(config.servo.depth), a.loop.gain, a.loop.period_s * 1000, camera, r.converged,
      r.trials.size(), 100.0 * r.convergence_rate(), a.loop.max_offset_m, a.loop.max_angle_deg,
      r.median_steps, r.median_final_error_px, r.max_final_error_px, a.loop.converged_px);
  // Joints with a count, as "J4 3, J5 1"; "none" without.
  const auto per_joint = [](const std::array<int, 6>& n) {
    std::vector<std::string> parts;
    for (std::size_t j = 0; j < 6; ++j) {
      if (n[j] > 0) parts.push_back(fmt::format("J{} {}", j + 1, n[j]));
    }
    return parts.empty() ? std::string("none") : fmt::format("{}", fmt::join(parts, ", "));
  };
  std::vector<std::string> outcomes;
  for (int k = 0; k < kTrialOutcomes; ++k) {
    const auto o = static_cast<TrialOutcome>(k);
    outcomes.push_back(fmt::format("{} {}", to_string(o), r.count(o)));
  }
  fmt::print("eval: outcomes: {}", fmt::join(outcomes, ", "));
  if (r.count(TrialOutcome::joint_limit) > 0) {
    fmt::print(" (joint limits: {})", per_joint(r.joint_limit_stops));
  }
  fmt::print("\n");
  if (on_arm) {
    fmt::print(
        "eval: arm: {} starts redrawn as unreachable (the move met a joint limit: {}; not "
        "reached: {}); {} trials met the damping near a singularity; largest command {:.3f} "
        "m/s, {:.3f} rad/s (limits {}, {})\n",
        r.redraws(), per_joint(r.redraws_joint_limit), r.redraws_not_reached, r.damped_trials,
        r.max_linear_speed, r.max_angular_speed, config.limits.linear_speed,
        config.limits.angular_speed);
  }
  // Every trial that did not converge, by number, up to a screenful (all of them in --json).
  constexpr int kShown = 20;
  int shown = 0, failed = 0;
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const ClosedLoopTrial& t = r.trials[i];
    if (t.converged) continue;
    if (++failed > kShown) continue;
    ++shown;
    std::string why(to_string(t.outcome));
    if (t.outcome == TrialOutcome::joint_limit) why += fmt::format(" (J{})", t.joint + 1);
    if (t.outcome == TrialOutcome::lost) why += fmt::format(" ({})", status_name(t.law_status));
    fmt::print(
        "eval: trial {}: {} after {} steps; start {:.3f} m, {:.1f} deg ({:.1f} px), final "
        "{:.2f} px{}\n",
        i, why, t.steps, t.start_offset_m, t.start_angle_deg, t.start_error_px, t.final_error_px,
        on_arm ? fmt::format(", smallest singular value {:.3f}", t.min_sigma) : std::string());
  }
  if (failed > shown) fmt::print("eval: ... and {} more (all in --json)\n", failed - shown);
  if (!a.json.empty()) {
    nlohmann::json j = closed_loop_to_json(r);
    j["law"] = enum_name(config.servo.law);
    std::ofstream out(a.json);
    out << j.dump(1) << "\n";
    if (!out) throw Failure(fmt::format("--json = {}: cannot write this file", a.json));
    fmt::print("eval: json   {}\n", a.json);
  }
  return 0;
}

/// `eval --compare KINDS`: each board kind on the same synth: footage, one table.
int run_compare_eval(const EvalArgs& a) {
  if (!a.detections.empty()) {
    throw Error(
        "--compare and --detections: the comparison renders and detects each board kind "
        "itself; give --input synth:SCENARIO[:LIGHTING[:SEED]] instead of --detections");
  }
  if (a.closed_loop) throw Error("--compare and --closed-loop: give one of them");
  if (!a.truth.empty()) {
    throw Error(
        "--compare and --truth: the comparison renders each board kind with its own "
        "truth; give --input synth:SCENARIO[:LIGHTING[:SEED]] alone");
  }
  if (a.detector.no_tracking) {
    throw Error(
        "--compare and --no-tracking: the comparison times both the tracking and the "
        "full-frame detector on every frame; its figures are the tracking one's");
  }
  if (a.detector.input.empty()) {
    throw Error(
        "--compare: needs --input synth:SCENARIO[:LIGHTING[:SEED]], rendered with each "
        "board kind");
  }
  const std::vector<BoardKind> kinds =
      for_flag("--compare", a.compare, [&] { return parse_board_kinds(a.compare); });
  if (a.detector.input.rfind("synth:", 0) != 0) {
    throw Error(
        fmt::format("--input = {}: the comparison renders each board kind anew and "
                    "needs synth:SCENARIO[:LIGHTING[:SEED]]",
                    a.detector.input));
  }
  if (!a.report.empty()) check_writable_folder("--report", a.report);
  if (!a.json.empty()) check_writable_file("--json", a.json);
  const Config config = config_or_default(a.detector.config);
  ComparisonOptions options;
  options.input = a.detector.input;
  options.max_frames = a.detector.frames;
  options.detector = a.detector.detector;
  options.eval = a.options;
  std::vector<std::string> names;
  for (const BoardKind k : kinds) names.emplace_back(enum_name(k));
  fmt::print(stderr, "eval: comparing {} on {}{}\n", fmt::join(names, ", "), a.detector.input,
             a.detector.frames > 0 ? fmt::format(", {} frames", a.detector.frames) : "");
  std::unique_ptr<ProgressLine> line;
  std::size_t current = kinds.size();
  const auto progress = [&](std::size_t kind, int frame, std::optional<int> total) {
    if (kind != current) {
      if (line) line->finish();
      current = kind;
      line = std::make_unique<ProgressLine>(fmt::format("eval: {}", names[kind]), total);
    }
    line->update(frame + 1);
  };
  const std::vector<KindComparison> results =
      for_flags({{"--input", a.detector.input}, {"--config", a.detector.config}}, [&] {
        return for_keys({{"--accurate-px", "accurate_px"}, {"--wrong-px", "wrong_px"}},
                        [&] { return compare_board_kinds(config, kinds, options, progress); });
      });
  if (line) line->finish();
  const std::string title =
      a.title.empty() ? fmt::format("Board kinds compared on {} frames of {}",
                                    results.front().detection.counts.frames, results.front().source)
                      : a.title;
  fmt::print("eval: {}\n\n{}\n", title, comparison_table(results));
  if (!a.report.empty()) {
    const std::vector<std::filesystem::path> files = for_flag(
        "--report", a.report, [&] { return write_comparison_report(results, a.report, title); });
    fmt::print("eval: report {}\n", files.front().string());
  }
  if (!a.json.empty()) {
    nlohmann::json j = comparison_to_json(results);
    j["title"] = title;
    j["input"] = a.detector.input;
    j["detector"] = a.detector.detector;
    std::ofstream out(a.json);
    out << j.dump(1) << "\n";
    if (!out) throw Failure(fmt::format("--json = {}: cannot write this file", a.json));
    fmt::print("eval: json   {}\n", a.json);
  }
  return 0;
}

int run_eval(const EvalArgs& a) {
  if (!a.compare.empty()) return run_compare_eval(a);
  if (a.closed_loop) {
    EvalArgs b = a;
    // IsMember has checked the names against the same tables.
    b.loop.camera = parse_enum<ClosedLoopCamera>(a.camera).value_or(ClosedLoopCamera::arm);
    b.loop.tcp = parse_enum<ClosedLoopTcp>(a.tcp).value_or(ClosedLoopTcp::board);
    b.loop.config_axes = a.axes_source == "config";
    return run_closed_loop_eval(b);
  }
  if (a.detector.input.empty() == a.detections.empty()) {
    throw Error(
        "--input or --detections: give exactly one, the frames to detect in or the CSV "
        "of an earlier `markerservo detect`");
  }
  // What can fail after the work fails before it.
  if (a.truth.empty() && a.detector.input.rfind("synth:", 0) != 0) {
    throw Error("--truth: required, unless --input is synth:... (which brings its own truth)");
  }
  if (!a.report.empty()) check_writable_folder("--report", a.report);
  if (!a.json.empty()) check_writable_file("--json", a.json);
  std::vector<Detection> detections;
  std::vector<FrameTruth> truth;
  std::string source;
  std::optional<double> mean_ms;
  if (!a.detections.empty()) {
    detections =
        for_flag("--detections", a.detections, [&] { return read_detection_csv(a.detections); });
    if (a.detector.frames > 0 && detections.size() > static_cast<std::size_t>(a.detector.frames)) {
      detections.resize(static_cast<std::size_t>(a.detector.frames));
    }
    source = a.detections;
  } else {
    DetectionSetup setup = open_detection(a.detector, "eval");
    // The frames evaluated lead, so that "--frames 120" of a longer source reads as such.
    std::optional<int> frames = setup.source->frame_count();
    if (a.detector.frames > 0)
      frames = std::min(frames.value_or(a.detector.frames), a.detector.frames);
    source = fmt::format("{}{}, {} detector{}",
                         frames ? fmt::format("{} frames of ", *frames) : std::string(),
                         setup.source->description(), a.detector.detector,
                         a.detector.no_tracking ? " without tracking" : "");
    fmt::print("eval: {}\n", source);
    std::fflush(stdout);
    DetectionRun run = run_with_progress(setup, a.detector, "eval", {}, false);
    detections = std::move(run.detections);
    truth = std::move(run.truth);
    mean_ms = run.mean_ms();
  }
  if (!a.truth.empty())
    truth = for_flag("--truth", a.truth, [&] { return read_truth_csv(a.truth); });
  // --frames evaluates the first frames of a longer truth.
  if (a.detector.frames > 0 && truth.size() > detections.size() &&
      detections.size() == static_cast<std::size_t>(a.detector.frames)) {
    truth.resize(detections.size());
  }
  const DetectionReport report =
      for_keys({{"--accurate-px", "accurate_px"}, {"--wrong-px", "wrong_px"}},
               [&] { return evaluate_detections(detections, truth, a.options); });
  const std::string title = a.title.empty() ? "Detection evaluation: " + source : a.title;
  const std::vector<TwistEval> twists =
      evaluate_laws(detections, truth, config_or_default(a.detector.config));
  const std::string twist_md = twist_tables(twists);

  if (!a.detections.empty()) fmt::print("eval: {}\n", source);  // from --input: named above
  fmt::print("\n{}\n", summary_table(report));
  if (mean_ms) fmt::print("eval: {:.3f} ms per frame on average\n", *mean_ms);
  fmt::print(
      "\nTwist check: each commanded axis regressed on the six true displacement axes\n\n{}\n",
      twist_md);
  fmt::print("\nFeel: what the operator feels, per law\n\n{}\n", feel_tables(twists));
  if (!a.report.empty()) {
    const std::vector<std::filesystem::path> files = for_flag("--report", a.report, [&] {
      std::vector<std::filesystem::path> written = write_detection_report(report, a.report, title);
      append_twist_report(twists, a.report);  // below the detection figures
      return written;
    });
    fmt::print("eval: report {}\n", files.front().string());
  }
  if (!a.json.empty()) {
    nlohmann::json j = report_to_json(report);
    j["title"] = title;
    j["source"] = source;
    j["twist"] = twist_to_json(twists);
    if (mean_ms) j["mean_ms"] = *mean_ms;
    std::ofstream out(a.json);
    out << j.dump(1) << "\n";
    if (!out) throw Failure(fmt::format("--json = {}: cannot write this file", a.json));
    fmt::print("eval: json   {}\n", a.json);
  }
  return 0;
}

}  // namespace

Action add_eval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* sub = app.add_subcommand(
      "eval",
      "Run the detector on footage with ground truth (or read a `detect` CSV) and report the "
      "thesis's figures: frames with one marker missed, with two or more missed, with a wrong "
      "detection; the detection rate, centre error statistics, per marker and per phase, with "
      "plots. Then the twist check per control law: each commanded axis regressed on the true "
      "displacement, and the creep: the share of frames with the board held still at its armed "
      "pose (within 5 mm and 1 degree, for 5 frames either side) in which some axis commands "
      "motion, and the largest command there; per axis the jitter (RMS of the command's "
      "frame-to-frame change beyond gain x the true change, over frames moving slower than "
      "5 cm/s or 10 deg/s), the lag (the delay of the command behind the true displacement "
      "that maximises their cross-correlation, in frames and ms) and the threshold (the "
      "median true displacement at which a command started from rest along that axis alone; "
      "the ramp scenario measures it). --report adds feel_threshold.png for ramp footage: the "
      "command against the displacement around the threshold.");
  CLI::Option* input = add_detector_options(sub, args->detector, false);
  CLI::Option* detections =
      sub->add_option("--detections", args->detections,
                      "evaluate this CSV of `markerservo detect` instead of running a detector");
  input->excludes(detections);
  sub->add_option("--truth", args->truth,
                  "ground-truth CSV of `markerservo synth` (default: the truth of a synth: input)");
  sub->add_option("--report", args->report, "write report.md and PNG plots into this folder");
  sub->add_option("--json", args->json,
                  "write the figures, per marker, per phase and per frame as JSON");
  sub->add_option("--title", args->title, "title of the report (default: names the input)");
  sub->add_option("--accurate-px", args->options.accurate_px,
                  "a marker within this of its truth is accurate [px]")
      ->capture_default_str();
  sub->add_option("--wrong-px", args->options.wrong_px,
                  "a marker further than this (or half the distance to its nearest neighbour) is a "
                  "wrong detection [px]")
      ->capture_default_str();
  sub->add_option(
      "--compare", args->compare,
      "instead: compare board kinds (comma-separated, of " + comparable_kind_names() +
          ") on the same synth: input, each kind's board derived from the "
          "configured one (same plate, marker places and outer size); prints one "
          "table, a row per phase and kind (detection rate, wrong, centre error, creep, "
          "jitter, lag, the twist check, full-frame and tracking time per frame); "
          "--report writes report.md with a plot per phase, --json every figure");
  sub->add_flag("--closed-loop", args->closed_loop,
                "instead: run the configured control law in closed loop, the camera on the "
                "simulated arm's flange (or free-flying), from seeded random offsets, and "
                "print the convergence rate, the final feature error and how every trial ended");
  sub->add_option("--closed-loop-camera", args->camera,
                  "closed loop: arm (on the RV-6S's flange, through the axis map, safety layer "
                  "and arm of `run --sink sim`) or free (moved by the twist itself, no limits: "
                  "the law alone)")
      ->check(CLI::IsMember(enum_name_list<ClosedLoopCamera>()))
      ->capture_default_str();
  sub->add_option("--closed-loop-tcp", args->tcp,
                  "closed loop, arm: the TCP the twist turns about: board (the armed board "
                  "centre, 0.8 m along the optical axis) or flange (as `run --sink sim`)")
      ->check(CLI::IsMember(enum_name_list<ClosedLoopTcp>()))
      ->capture_default_str();
  sub->add_option("--closed-loop-axes", args->axes_source,
                  "closed loop, arm: the axis map: mount (the camera mount's, [z, -x, -y, rz, "
                  "-rx, -ry] for the forward-looking camera) or config (axes.map as configured)")
      ->check(CLI::IsMember({"mount", "config"}))
      ->capture_default_str();
  require_integer(
      sub->add_option("--trials", args->loop.trials, "closed loop: trials")->capture_default_str(),
      1);
  sub->add_option("--seed", args->loop.seed, "closed loop: random seed")->capture_default_str();
  require_number(sub->add_option("--max-offset", args->loop.max_offset_m,
                                 "closed loop: largest start offset [m]")
                     ->capture_default_str(),
                 0.0);
  require_number(sub->add_option("--max-angle", args->loop.max_angle_deg,
                                 "closed loop: largest start rotation [deg]")
                     ->capture_default_str(),
                 0.0, 90.0);
  require_number(sub->add_option("--noise-px", args->loop.noise_px,
                                 "closed loop: Gaussian noise on the marker centres [px]")
                     ->capture_default_str(),
                 0.0);
  return [args] { return run_eval(*args); };
}

}  // namespace markerservo::cli
