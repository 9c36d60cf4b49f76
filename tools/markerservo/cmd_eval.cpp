// `markerservo eval`: the detector against ground truth, as the thesis's figures and a report.
#include <fmt/format.h>

#include <fstream>

#include "commands.hpp"
#include "common.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/closed_loop.hpp"
#include "markerservo/eval/detection_csv.hpp"
#include "markerservo/eval/detection_eval.hpp"
#include "markerservo/eval/twist_eval.hpp"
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
};

int run_closed_loop_eval(const EvalArgs& a) {
  const Config config = config_or_default(a.detector.config);
  fmt::print(stderr, "eval: closed loop, law {}, {} trials\n", config.servo.law, a.loop.trials);
  ProgressLine line("eval", a.loop.trials);
  const ClosedLoopResult r = run_closed_loop(config, a.loop, [&](int t) { line.update(t + 1); });
  line.finish();
  fmt::print(
      "eval: closed loop, law {} (L at {}, {} depth), gain {} /s, {} ms period: {} of {} trials "
      "converged ({:.2f} %) from offsets up to {} m and {} deg; median {} steps; final feature "
      "error median {:.4f} px, worst converged {:.4f} px (threshold {} px)\n",
      config.servo.law, config.servo.interaction, config.servo.depth, a.loop.gain,
      a.loop.period_s * 1000, r.converged, r.trials.size(), 100.0 * r.convergence_rate(),
      a.loop.max_offset_m, a.loop.max_angle_deg, r.median_steps, r.median_final_error_px,
      r.max_final_error_px, a.loop.converged_px);
  if (!a.json.empty()) {
    nlohmann::json j = closed_loop_to_json(r);
    j["law"] = config.servo.law;
    std::ofstream out(a.json);
    out << j.dump(1) << "\n";
    if (!out) throw Error(fmt::format("--json = {}: cannot write this file", a.json));
    fmt::print("eval: json   {}\n", a.json);
  }
  return 0;
}

int run_eval(const EvalArgs& a) {
  if (a.closed_loop) return run_closed_loop_eval(a);
  if (a.detector.input.empty() == a.detections.empty()) {
    throw Error(
        "--input or --detections: give exactly one, the frames to detect in or the CSV "
        "of an earlier `markerservo detect`");
  }
  std::vector<Detection> detections;
  std::vector<FrameTruth> truth;
  std::string source;
  std::optional<double> mean_ms;
  if (!a.detections.empty()) {
    detections = read_detection_csv(a.detections);
    if (a.detector.frames > 0 && detections.size() > static_cast<std::size_t>(a.detector.frames)) {
      detections.resize(static_cast<std::size_t>(a.detector.frames));
    }
    source = a.detections;
  } else {
    DetectionSetup setup = open_detection(a.detector, "eval");
    source = fmt::format("{}, {} detector{}", setup.source->description(), a.detector.detector,
                         a.detector.no_tracking ? " without tracking" : "");
    DetectionRun run = run_with_progress(setup, a.detector, "eval");
    detections = std::move(run.detections);
    truth = std::move(run.truth);
    mean_ms = run.mean_ms();
  }
  if (!a.truth.empty()) {
    truth = read_truth_csv(a.truth);
  } else if (truth.empty()) {
    throw Error("--truth: required, unless --input is synth:... (which brings its own truth)");
  }
  // --frames evaluates the first frames of a longer truth.
  if (a.detector.frames > 0 && truth.size() > detections.size() &&
      detections.size() == static_cast<std::size_t>(a.detector.frames)) {
    truth.resize(detections.size());
  }
  const DetectionReport report = evaluate_detections(detections, truth, a.options);
  const std::string title = a.title.empty() ? "Detection evaluation: " + source : a.title;
  const std::vector<TwistEval> twists =
      evaluate_laws(detections, truth, config_or_default(a.detector.config));
  const std::string twist_md = twist_tables(twists);

  fmt::print("eval: {}\n\n{}\n", source, summary_table(report));
  if (mean_ms) fmt::print("eval: {:.3f} ms per frame on average\n", *mean_ms);
  fmt::print(
      "\nTwist check: each commanded axis regressed on the six true displacement axes\n\n{}\n",
      twist_md);
  if (!a.report.empty()) {
    const std::vector<std::filesystem::path> files =
        write_detection_report(report, a.report, title);
    append_twist_report(twists, a.report);  // below the detection figures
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
    if (!out) throw Error(fmt::format("--json = {}: cannot write this file", a.json));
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
      "plots.");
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
  sub->add_flag("--closed-loop", args->closed_loop,
                "instead: run the configured control law in closed loop with a free-flying "
                "camera from seeded random offsets, and print the convergence rate and the "
                "final feature error");
  sub->add_option("--trials", args->loop.trials, "closed loop: trials")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--seed", args->loop.seed, "closed loop: random seed")->capture_default_str();
  sub->add_option("--max-offset", args->loop.max_offset_m, "closed loop: largest start offset [m]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--max-angle", args->loop.max_angle_deg,
                  "closed loop: largest start rotation [deg]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 90.0));
  sub->add_option("--noise-px", args->loop.noise_px,
                  "closed loop: Gaussian noise on the marker centres [px]")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  return [args] { return run_eval(*args); };
}

}  // namespace markerservo::cli
