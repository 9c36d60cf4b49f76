// `markerservo eval`: the detector against ground truth, as the thesis's figures and a report.
#include <fmt/format.h>

#include <fstream>

#include "commands.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/detection_csv.hpp"
#include "markerservo/eval/detection_eval.hpp"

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
};

int run_eval(const EvalArgs& a) {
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

  fmt::print("eval: {}\n\n{}\n", source, summary_table(report));
  if (mean_ms) fmt::print("eval: {:.3f} ms per frame on average\n", *mean_ms);
  if (!a.report.empty()) {
    const std::vector<std::filesystem::path> files =
        write_detection_report(report, a.report, title);
    fmt::print("eval: report {}\n", files.front().string());
  }
  if (!a.json.empty()) {
    nlohmann::json j = report_to_json(report);
    j["title"] = title;
    j["source"] = source;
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
  return [args] { return run_eval(*args); };
}

}  // namespace markerservo::cli
