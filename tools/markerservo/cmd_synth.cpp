// `markerservo synth`: renders footage of the hand-held board with ground truth.
#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <optional>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/config/config_edit.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/calibration_views.hpp"
#include "markerservo/synth/footage.hpp"
#include "progress.hpp"

namespace markerservo::cli {
namespace {

struct SynthArgs {
  std::string config;
  std::string scenario = "axes";
  std::string lighting = "afternoon";
  std::uint64_t seed = 1;
  std::string size;
  double fps = 30.0;
  int frames = 0;
  int supersample = 4;
  bool no_clutter = false;
  bool no_distractors = false;
  bool no_hand = false;
  bool list = false;
  std::string output = "synth.avi";
  std::string images;
  std::string truth = "synth_truth.csv";
  int threads = 0;
  std::string calibration_views;
  TargetArgs target;
  int views = 12;
  double blur_px = 0;
};

/// `synth --calibration-views`: views of a calibration target seen by the config's camera,
/// and that camera as the truth to compare a calibration with.
int run_calibration_views(const SynthArgs& a, const Config& config) {
  const CalibrationTarget target = target_of(a.target);
  CalibrationRenderOptions render;
  render.supersample = a.supersample;
  render.blur_px = a.blur_px;
  check_writable_folder("--calibration-views", a.calibration_views);
  const std::vector<std::filesystem::path> files =
      for_flags({{"--calibration-views", a.calibration_views}}, [&] {
        return write_calibration_views(config.camera, target, a.views, a.calibration_views, a.seed,
                                       render);
      });
  const CameraModel& c = config.camera;
  const auto& d = c.distortion;
  fmt::print("synth: {} views of a {} in {}/view_NNN.png, seed {}\n", files.size(),
             describe_target(target), a.calibration_views, a.seed);
  fmt::print(
      "synth: the camera: {}x{}, fx {:g}, fy {:g}, cx {:g}, cy {:g} px; distortion k1 {:g}, k2 "
      "{:g}, p1 {:g}, p2 {:g}, k3 {:g}\n",
      c.width, c.height, c.fx, c.fy, c.cx, c.cy, d[0], d[1], d[2], d[3], d[4]);
  // The truth as a config file of its own, beside the views.
  const std::filesystem::path truth =
      std::filesystem::path(a.calibration_views) / "camera_truth.yaml";
  std::ofstream out(truth);
  out << "# The camera that markerservo synth --calibration-views rendered these views with.\n"
      << set_camera_intrinsics("", c, "camera").text;
  if (!out) throw Failure(fmt::format("{}: cannot write this file", truth.string()));
  fmt::print("synth: truth  {}\n", truth.string());
  return 0;
}

/// Parses "WxH" into the camera size, keeping the field of view.
void apply_size(Config& config, const std::string& text) {
  int w = 0;
  int h = 0;
  char x = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w < 16 ||
      h < 16 || w > 8192 || h > 8192) {
    throw Error(fmt::format(
        "--size = \"{}\": must be WIDTHxHEIGHT, each in [16, 8192], e.g. 1280x720", text));
  }
  const double scale = static_cast<double>(w) / config.camera.width;
  CameraModel& c = config.camera;
  // Same field of view at the new resolution.
  c.fx *= scale;
  c.fy *= scale;
  c.cx = (c.cx + 0.5) * scale - 0.5;
  c.cy = (c.cy + 0.5) * (static_cast<double>(h) / c.height) - 0.5;
  c.width = w;
  c.height = h;
}

int run_synth(const SynthArgs& a) {
  if (a.list) {
    for (const ScenarioInfo& s : scenario_catalogue()) {
      fmt::print("{:<10} {:5.1f} s  {}\n", s.name, s.duration_s, s.description);
    }
    fmt::print("lighting presets: {}\n", fmt::join(lighting_names(), ", "));
    return 0;
  }
  Config config = config_or_default(a.config);
  if (!a.size.empty()) apply_size(config, a.size);
  if (!a.calibration_views.empty()) return run_calibration_views(a, config);
  FootageOptions o;
  o.scenario = a.scenario;
  o.lighting = a.lighting;
  o.seed = a.seed;
  o.fps = a.fps;
  o.max_frames = a.frames;
  o.render.supersample = a.supersample;
  o.render.hand = !a.no_hand;
  o.render.background.clutter = !a.no_clutter;
  o.render.background.distractors = !a.no_distractors;
  o.video = a.output;
  o.images = a.images;
  o.truth = a.truth;
  o.threads = a.threads;

  // The frame count comes with the first report, from the scenario's length.
  std::optional<ProgressLine> line;
  const FootageSummary s =
      for_flags({{"--scenario", a.scenario},
                 {"--lighting", a.lighting},
                 {"--output", a.output},
                 {"--images", a.images},
                 {"--truth", a.truth}},
                [&] {
                  return render_footage(config, o, [&line](int done, int total) {
                    if (!line) line.emplace("synth", total);
                    line->update(done);
                  });
                });
  if (line) line->finish();
  fmt::print("synth: scenario {} under {} light, seed {}, {}x{} at {} fps\n", a.scenario,
             a.lighting, a.seed, config.camera.width, config.camera.height, a.fps);
  fmt::print(
      "synth: {} frames in {:.1f} s ({:.1f} ms per frame); largest blur {:.1f} px; {} "
      "frames with a marker hidden or outside\n",
      s.frames, s.seconds, 1000.0 * s.seconds / std::max(1, s.frames), s.max_blur_px,
      s.frames_with_hidden_marker);
  if (!o.video.empty()) fmt::print("synth: video  {}\n", o.video.string());
  if (!o.images.empty()) fmt::print("synth: images {}/frame_NNNNNN.png\n", o.images.string());
  if (!o.truth.empty()) fmt::print("synth: truth  {}\n", o.truth.string());
  return 0;
}

}  // namespace

Action add_synth(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* sub = app.add_subcommand(
      "synth",
      "Render footage of the board held by a hand in front of a camera, with a ground-truth CSV "
      "(board pose, displacement from the first pose, each marker's projected centre and "
      "visibility).");
  sub->add_option("--config", args->config, "configuration file (default: built-in)");
  sub->add_option("--scenario", args->scenario, "motion to render (see --list)")
      ->capture_default_str();
  sub->add_option("--lighting", args->lighting, "morning | afternoon | evening | clean")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "random seed: same seed, same footage")
      ->capture_default_str();
  sub->add_option("--size", args->size,
                  "WIDTHxHEIGHT, e.g. 1280x720 (default: the config's camera)");
  require_number(sub->add_option("--fps", args->fps, "frame rate [1/s]")->capture_default_str(),
                 0.0, 1000.0, true);
  require_integer(
      sub->add_option("--frames", args->frames, "stop after N frames (default: whole scenario)"),
      0);
  require_integer(
      sub->add_option("--supersample", args->supersample, "rays per pixel along each axis [1..8]")
          ->capture_default_str(),
      1, 8);
  sub->add_flag("--no-clutter", args->no_clutter, "plain wall instead of a room");
  sub->add_flag("--no-distractors", args->no_distractors,
                "no blobs in the marker colours and no look-alike markers");
  sub->add_flag("--no-hand", args->no_hand, "no hand holding the board");
  sub->add_option("-o,--output", args->output, "video file: .avi, .mkv or .mp4; \"\" for none")
      ->capture_default_str();
  sub->add_option("--images", args->images, "also write every frame as PNG into this folder");
  sub->add_option("--truth", args->truth, "ground-truth CSV; \"\" for none")->capture_default_str();
  sub->add_option("--threads", args->threads, "render threads (default: all cores)");
  sub->add_flag("--list", args->list, "list the scenarios and lighting presets, then exit");
  sub->add_option("--calibration-views", args->calibration_views,
                  "instead of footage, render views of a calibration target (--pattern, --rows, "
                  "--columns, --square-mm) seen by the config's camera, with its distortion, "
                  "into this folder, and that camera as camera_truth.yaml")
      ->type_name("FOLDER");
  add_target_options(sub, args->target);
  require_integer(sub->add_option("--views", args->views, "--calibration-views: how many, 1..1000")
                      ->capture_default_str(),
                  1, 1000);
  require_number(sub->add_option("--blur-px", args->blur_px,
                                 "--calibration-views: Gaussian blur of every view, sigma [px]")
                     ->capture_default_str(),
                 0.0, 50.0);
  return [args] { return run_synth(*args); };
}

}  // namespace markerservo::cli
