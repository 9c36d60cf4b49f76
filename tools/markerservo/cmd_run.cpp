// `markerservo run`: frames in, the controller's twist out, through the safety layer to the
// sinks.
#include <fmt/format.h>

#include <chrono>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/tool_path.hpp"
#include "markerservo/eval/twist_csv.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/sinks/melfa_sink.hpp"
#include "markerservo/sinks/sink_factory.hpp"

namespace markerservo::cli {
namespace {

struct RunArgs {
  DetectorArgs detector;
  bool headless = false;
  std::string csv;
  int arm_frame = -1;
  std::vector<std::string> sinks;
  bool enable = false;
  std::string pace = "auto";
  std::string tool_csv;
  std::string tool_plot;
};

int run_run(const RunArgs& a) {
  if (!a.headless) {
    throw Error("--headless: required for now; the live window is not part of this build yet");
  }
  if ((!a.tool_csv.empty() || !a.tool_plot.empty()) &&
      std::find(a.sinks.begin(), a.sinks.end(), "sim") == a.sinks.end()) {
    throw Error("--tool-path/--tool-plot: need the simulated arm, --sink sim");
  }
  DetectionSetup setup = open_detection(a.detector, "run");
  const Config& config = setup.config;
  ServoController controller(config, nullptr);
  std::optional<TwistCsvWriter> csv;
  if (!a.csv.empty()) csv.emplace(a.csv);

  std::vector<std::unique_ptr<Sink>> sinks;
  std::vector<std::reference_wrapper<Sink>> refs;
  SimArmSink* sim = nullptr;
  for (const std::string& spec : a.sinks) {
    sinks.push_back(make_sink(spec, config));
    refs.emplace_back(*sinks.back());
    if (auto* s = dynamic_cast<SimArmSink*>(sinks.back().get())) sim = s;
  }
  std::optional<ControlLoop> loop;
  if (!sinks.empty()) {
    loop.emplace(config.limits, refs, config.robot.rate_hz);
    loop->set_enabled(a.enable);
    if (!a.enable) {
      fmt::print(stderr,
                 "run: the dead-man is released (no --enable): the sinks get zero commands\n");
    }
  }
  const bool realtime = a.pace == "realtime" || (a.pace == "auto" && loop.has_value());
  const double fps = setup.source->fps() > 0 ? setup.source->fps() : 30.0;
  const auto start = std::chrono::steady_clock::now();

  int armed_at = -1, valid = 0, frames = 0;
  std::array<int, 4> statuses{};
  const auto on_frame = [&](int i, const cv::Mat&, const Detection& d) {
    // Arm at the first frame (from --arm-frame on) that shows the whole board.
    if (armed_at < 0 && i >= std::max(0, a.arm_frame) && controller.arm(d)) armed_at = i;
    const ServoOutput out = controller.update(d);
    ++frames;
    valid += out.valid() ? 1 : 0;
    ++statuses[static_cast<std::size_t>(out.status)];
    const Vector6d robot = controller.to_robot(out.twist);
    if (csv) csv->write(i, out, robot);
    if (loop) {
      loop->submit(out.valid() ? std::optional<Vector6d>(robot) : std::nullopt, loop->now_s());
    }
    if (realtime) {
      std::this_thread::sleep_until(start + std::chrono::duration<double>((i + 1) / fps));
    }
  };
  (void)run_with_progress(setup, a.detector, "run", on_frame);
  if (loop) loop->stop();

  fmt::print("run: {} frames, law {} (L at {}, {} depth), ", frames, config.servo.law,
             config.servo.interaction, config.servo.depth);
  if (armed_at < 0) {
    fmt::print("never armed: no frame showed all four markers\n");
  } else {
    fmt::print("armed at frame {}; a command in {} frames ({:.1f} %)\n", armed_at, valid,
               frames ? 100.0 * valid / frames : 0.0);
    fmt::print("run: no command: {} not armed, {} with fewer than three markers, {} singular\n",
               statuses[static_cast<std::size_t>(LawStatus::not_armed)],
               statuses[static_cast<std::size_t>(LawStatus::too_few_markers)],
               statuses[static_cast<std::size_t>(LawStatus::singular)]);
  }
  if (csv) fmt::print("run: csv {}\n", a.csv);
  for (const auto& s : sinks) {
    if (const auto* melfa = dynamic_cast<const MelfaSink*>(s.get())) {
      fmt::print("run: sink {}\n", describe(melfa->status(), s->name()));
    } else {
      fmt::print("run: sink {}\n", s->name());
    }
  }
  if (loop) {
    for (const std::string& e : loop->sink_errors()) fmt::print(stderr, "run: sink error: {}\n", e);
  }
  if (sim) {
    const std::vector<ToolPoseSample> path = sim->pose_log();
    if (!path.empty()) {
      const ToolPathSummary t = summarise_tool_path(path);
      fmt::print(
          "run: simulated arm: {} commands, tool moved ({:+.1f}, {:+.1f}, {:+.1f}) mm, "
          "{:.1f} mm travelled\n",
          path.size(), 1000 * t.moved.x(), 1000 * t.moved.y(), 1000 * t.moved.z(),
          1000 * t.travelled);
    }
    if (!a.tool_csv.empty()) {
      write_tool_path_csv(path, a.tool_csv);
      fmt::print("run: tool path {}\n", a.tool_csv);
    }
    if (!a.tool_plot.empty()) {
      write_tool_path_plot(path, a.tool_plot, "Simulated RV-6S: tool centre from its start");
      fmt::print("run: tool plot {}\n", a.tool_plot);
    }
  }
  return 0;
}

}  // namespace

Action add_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand(
      "run",
      "Run the controller: detect the board in every frame, arm on the first frame that shows "
      "all four markers (or from --arm-frame on), compute the twist of the board's "
      "displacement with the configured control law, and send it through the safety layer "
      "to the sinks.");
  add_detector_options(sub, args->detector, true);
  sub->add_flag("--headless", args->headless, "no window (required in this build)");
  sub->add_option("--csv", args->csv,
                  "write frame,valid,vx,vy,vz,wx,wy,wz (the controller twist, camera axes, "
                  "before the axis map), status, markers, the displacement and the robot-axis "
                  "twist per frame");
  sub->add_option("--arm-frame", args->arm_frame,
                  "arm at this frame, or the first after it with all four markers (default: "
                  "the first such frame)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--sink", args->sinks,
                  "send the safety-filtered twist here; repeat for several: " + sink_forms());
  sub->add_flag("--enable", args->enable,
                "hold the dead-man for the whole run (headless); without it the sinks get "
                "zero commands");
  sub->add_option("--pace", args->pace,
                  "realtime: frames at the source's rate; fast: as fast as possible; auto: "
                  "realtime with a sink, else fast")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "realtime", "fast"}));
  sub->add_option("--tool-path", args->tool_csv, "with --sink sim: write the tool path CSV");
  sub->add_option("--tool-plot", args->tool_plot, "with --sink sim: plot the tool path (PNG)");
  return [args] { return run_run(*args); };
}

}  // namespace markerservo::cli
