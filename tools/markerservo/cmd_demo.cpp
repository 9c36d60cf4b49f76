// `markerservo demo`: the whole system on synthetic footage, no hardware: render, detect,
// control law, safety layer, simulated arm, and the report.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <optional>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/detection_eval.hpp"
#include "markerservo/eval/detection_run.hpp"
#include "markerservo/eval/tool_path.hpp"
#include "markerservo/eval/twist_eval.hpp"
#include "markerservo/sim/sim_run.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/synth_source.hpp"
#include "markerservo/view/overlay.hpp"
#include "progress.hpp"

namespace markerservo::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string config;
  std::string out = "out/demo";
  std::string scenario = "axes";
  std::string lighting = "afternoon";
  std::uint64_t seed = 1;
  int frames = 0;
};

int run_demo(const DemoArgs& a) {
  const Config config = config_or_default(a.config);
  const fs::path out(a.out);
  check_writable_folder("--out", out);
  const fs::path footage = out / "footage.avi", truth_csv = out / "truth.csv";

  // 1. Synthetic footage with its ground truth.
  FootageOptions f;
  f.scenario = a.scenario;
  f.lighting = a.lighting;
  f.seed = a.seed;
  f.video = footage;
  f.truth = truth_csv;
  f.max_frames = a.frames;
  fmt::print(stderr, "demo: rendering {} under {} light\n", a.scenario, a.lighting);
  std::optional<ProgressLine> render_line;
  const FootageSummary rendered =
      for_flags({{"--scenario", a.scenario}, {"--lighting", a.lighting}}, [&] {
        return render_footage(config, f, [&](int done, int total) {
          if (!render_line) render_line.emplace("demo: render", total);
          render_line->update(done);
        });
      });
  if (render_line) render_line->finish();

  // 2. Detection on the video as a camera would give it (JPEG-compressed frames).
  std::unique_ptr<FrameSource> source = open_input(footage.string(), config);
  std::unique_ptr<Detector> detector =
      make_detector(config.board, config.camera, {"fast", true, config.detector});
  ProgressLine detect_line("demo: detect", rendered.frames);
  const DetectionRun detections =
      run_detector(*source, *detector, 0,
                   [&](int i, const cv::Mat&, const Detection&) { detect_line.update(i + 1); });
  detect_line.finish();
  const std::vector<FrameTruth> truth = read_truth_csv(truth_csv);

  // 3. Control law, safety layer and simulated arm in simulated time.
  SimRunOptions sim_options;
  sim_options.fps = f.fps;
  const SimRunResult sim = simulate_run(config, detections.detections, sim_options);

  // 4. The annotated video: armed pose red, detection green, the twist as bars.
  {
    std::unique_ptr<FrameSource> again = open_input(footage.string(), config);
    const fs::path annotated = out / "annotated.avi";
    cv::VideoWriter video = open_video_writer(
        annotated, f.fps, cv::Size(config.camera.width, config.camera.height), 90);
    ProgressLine line("demo: annotate", rendered.frames);
    for (std::size_t i = 0; i < sim.outputs.size(); ++i) {
      std::optional<cv::Mat> next = again->next();
      if (!next) break;
      cv::Mat& frame = *next;
      if (frame.type() != CV_8UC3 ||
          frame.size() != cv::Size(config.camera.width, config.camera.height))
        continue;
      const ServoOutput& o = sim.outputs[i];
      if (sim.arm_frame >= 0 && static_cast<int>(i) >= sim.arm_frame) {
        draw_armed(frame, detections.detections[static_cast<std::size_t>(sim.arm_frame)]);
      }
      draw_detection(frame, o.detection);
      draw_twist_bars(frame, o.twist, config.limits.linear_speed, config.limits.angular_speed,
                      fmt::format("{} {}  law {}", status_name(o.status),
                                  o.valid() ? "" : "(no command)", enum_name(config.servo.law)));
      video.write(frame);
      line.update(static_cast<int>(i) + 1);
    }
    line.finish();
  }

  // 5. The report: detection figures, twist check, tool path.
  const fs::path report_dir = out / "report";
  const DetectionReport report = evaluate_detections(detections.detections, truth);
  const std::string title =
      fmt::format("markerservo demo: {} under {} light", a.scenario, a.lighting);
  const std::vector<fs::path> files = write_detection_report(report, report_dir, title);
  const std::vector<TwistEval> twists = evaluate_laws(detections.detections, truth, config);
  append_twist_report(twists, report_dir);
  write_tool_path_csv(sim.tool_path, out / "tool_path.csv");
  write_tool_path_plot(sim.tool_path, report_dir / "tool_path.png",
                       "Simulated RV-6S driven by the board: tool centre from its start");
  {
    std::ofstream md(files.front(), std::ios::app);
    md << "\n## The simulated arm\n\nThe safety-filtered twist drove the simulated RV-6S at "
       << config.robot.rate_hz << " Hz (axis map "
       << fmt::format("{}", fmt::join(config.axes.map, " "))
       << ").\n\n![tool path](tool_path.png)\n";
  }

  // 6. A short summary.
  const ToolPathSummary path = summarise_tool_path(sim.tool_path);
  fmt::print("demo: {} frames of {} under {} light rendered in {:.1f} s\n", rendered.frames,
             a.scenario, a.lighting, rendered.seconds);
  fmt::print(
      "demo: detection: every visible marker within 1.5 px in {:.1f} % of frames, {} with "
      "a wrong identity, centre error {:.3f} px RMS, {:.3f} ms per frame\n",
      100.0 * report.counts.detection_rate(), report.counts.wrong, report.error.rms,
      detections.mean_ms());
  fmt::print("demo: twist ({} law): {}\n", enum_name(config.servo.law),
             twist_summary(twists.front().regression));
  fmt::print(
      "demo: simulated arm: armed at frame {}, {} commands ({} halted), tool travelled "
      "{:.0f} mm, ended ({:+.1f}, {:+.1f}, {:+.1f}) mm from its start\n",
      sim.arm_frame, sim.commands.size(), sim.halted, 1000 * path.travelled, 1000 * path.moved.x(),
      1000 * path.moved.y(), 1000 * path.moved.z());
  fmt::print("demo: report {}\ndemo: video  {}\n", files.front().string(),
             (out / "annotated.avi").string());
  return 0;
}

}  // namespace

Action add_demo(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* sub = app.add_subcommand(
      "demo",
      "The whole system with no hardware: renders a synthetic scenario, detects the board, runs "
      "the control law, the safety layer and the simulated arm, and writes an annotated video, "
      "the evaluation report with plots of the twist and the tool path, and a summary.");
  sub->add_option("--config", args->config, "configuration file (default: built-in)");
  sub->add_option("--out", args->out, "output folder")->capture_default_str();
  sub->add_option("--scenario", args->scenario, "synthetic scenario (see synth --list)")
      ->capture_default_str();
  sub->add_option("--lighting", args->lighting, "morning | afternoon | evening | clean")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "random seed of the scene")->capture_default_str();
  require_integer(
      sub->add_option("--frames", args->frames, "render only the first N frames (default: all)"),
      0);
  return [args] { return run_demo(*args); };
}

}  // namespace markerservo::cli
