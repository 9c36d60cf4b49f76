// `markerservo run`: frames in, the controller's twist out, frame by frame.
#include <fmt/format.h>

#include <optional>

#include "commands.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/twist_csv.hpp"
#include "markerservo/servo_controller.hpp"

namespace markerservo::cli {
namespace {

struct RunArgs {
  DetectorArgs detector;
  bool headless = false;
  std::string csv;
  int arm_frame = -1;
};

int run_run(const RunArgs& a) {
  if (!a.headless) {
    throw Error("--headless: required for now; the live window is not part of this build yet");
  }
  DetectionSetup setup = open_detection(a.detector, "run");
  ServoController controller(setup.config, nullptr);
  std::optional<TwistCsvWriter> csv;
  if (!a.csv.empty()) csv.emplace(a.csv);
  int armed_at = -1, valid = 0, frames = 0;
  std::array<int, 4> statuses{};
  const auto on_frame = [&](int i, const cv::Mat&, const Detection& d) {
    // Arm at the first frame (from --arm-frame on) that shows the whole board.
    if (armed_at < 0 && i >= std::max(0, a.arm_frame) && controller.arm(d)) armed_at = i;
    const ServoOutput out = controller.update(d);
    ++frames;
    valid += out.valid() ? 1 : 0;
    ++statuses[static_cast<std::size_t>(out.status)];
    if (csv) csv->write(i, out, controller.to_robot(out.twist));
  };
  (void)run_with_progress(setup, a.detector, "run", on_frame);
  fmt::print("run: {} frames, law {} (L at {}, {} depth), ", frames, setup.config.servo.law,
             setup.config.servo.interaction, setup.config.servo.depth);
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
  return 0;
}

}  // namespace

Action add_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand(
      "run",
      "Run the controller: detect the board in every frame, arm on the first frame that shows "
      "all four markers (or from --arm-frame on), and compute the twist of the board's "
      "displacement with the configured control law.");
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
  return [args] { return run_run(*args); };
}

}  // namespace markerservo::cli
