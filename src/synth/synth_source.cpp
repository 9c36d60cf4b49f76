#include "markerservo/synth/synth_source.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <opencv2/core/utility.hpp>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"

namespace markerservo {
namespace {

using Clock = std::chrono::steady_clock;

/// synth: footage is played at this rate, as `synth` writes it [1/s].
constexpr double kSynthFps = 30.0;

class SynthSource final : public FrameSource {
 public:
  SynthSource(const Config& config, const std::string& scenario, const std::string& lighting,
              std::uint64_t seed)
      : camera_(config.camera),
        board_(config.board),
        scenario_(scenario, seed),
        lighting_(lighting_preset(lighting)),
        renderer_(config.camera, config.board, lighting_, RenderOptions{}, seed),
        seed_(seed),
        total_(footage_frames(scenario_, kSynthFps, 0)),
        armed_(scenario_.at(0.0).T_camera_board) {}

  std::optional<cv::Mat> next() override {
    if (ready_ == frames_.size()) render_batch();
    if (ready_ == frames_.size()) return std::nullopt;
    truth_ = truths_[ready_];
    captured_ = playback_.capture_time(handed_out_++, kSynthFps);
    return std::move(frames_[ready_++]);
  }
  Clock::time_point capture_time() const override { return captured_; }
  double fps() const override { return kSynthFps; }
  cv::Size size() const override { return {camera_.width, camera_.height}; }
  std::string description() const override {
    return fmt::format("synth {} under {} light, seed {} ({}x{}, {} frames)", scenario_.name(),
                       lighting_.name, seed_, camera_.width, camera_.height, total_);
  }
  std::optional<int> frame_count() const override { return total_; }
  std::optional<FrameTruth> truth() const override { return truth_; }

 private:
  CameraModel camera_;
  BoardModel board_;
  Scenario scenario_;
  Lighting lighting_;
  SceneRenderer renderer_;
  std::uint64_t seed_;
  int total_;
  Eigen::Isometry3d armed_;
  // Renders the next few frames in parallel. The same instants, truth and noise seed per
  // frame as render_footage, so a synth: source gives the frames `synth` writes as PNG.
  void render_batch() {
    const int threads = std::max(1, cv::getNumThreads());
    const int count = std::min(2 * threads, total_ - index_);
    frames_.assign(static_cast<std::size_t>(std::max(0, count)), cv::Mat());
    truths_.assign(frames_.size(), FrameTruth{});
    ready_ = 0;
    std::vector<std::vector<SceneState>> shutters(frames_.size());
    for (std::size_t k = 0; k < frames_.size(); ++k) {
      const int i = index_ + static_cast<int>(k);
      const double t = i / kSynthFps;
      double blur = 0;
      shutters[k] = shutter_states(scenario_, camera_, board_, t, lighting_.exposure_time, blur);
      truths_[k] = compute_truth(camera_, board_, scenario_.at(t), armed_, i, t, blur);
    }
    cv::parallel_for_(cv::Range(0, count), [&](const cv::Range& r) {
      for (int k = r.start; k < r.end; ++k) {
        const auto j = static_cast<std::size_t>(k);
        frames_[j] = renderer_.render(shutters[j], static_cast<std::uint64_t>(index_ + k));
      }
    });
    index_ += std::max(0, count);
  }

  int index_ = 0;  // next frame to render
  std::vector<cv::Mat> frames_;
  std::vector<FrameTruth> truths_;
  std::size_t ready_ = 0;  // next of frames_ to return
  std::optional<FrameTruth> truth_;
  PlaybackClock playback_;
  int handed_out_ = 0;
  Clock::time_point captured_;
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) return parts;
    begin = end + 1;
  }
}

}  // namespace

std::unique_ptr<FrameSource> open_synth_source(const std::string& spec, const Config& config) {
  const std::vector<std::string> parts = split(spec.substr(6), ':');
  if (parts.size() > 3 || parts[0].empty()) {
    throw Error(fmt::format("{}: must be synth:SCENARIO[:LIGHTING[:SEED]]", spec));
  }
  const std::string& scenario = parts[0];
  const std::string lighting = parts.size() > 1 ? parts[1] : "afternoon";
  std::uint64_t seed = 1;
  const auto& catalogue = scenario_catalogue();
  if (std::none_of(catalogue.begin(), catalogue.end(),
                   [&](const ScenarioInfo& s) { return s.name == scenario; })) {
    std::vector<std::string> names;
    for (const ScenarioInfo& s : catalogue) names.push_back(s.name);
    throw Error(fmt::format("{}: unknown scenario \"{}\"; known are {}", spec, scenario,
                            fmt::join(names, ", ")));
  }
  const auto& presets = lighting_names();
  if (std::find(presets.begin(), presets.end(), lighting) == presets.end()) {
    throw Error(fmt::format("{}: unknown lighting \"{}\"; known are {}", spec, lighting,
                            fmt::join(presets, ", ")));
  }
  if (parts.size() > 2) {
    const std::string& text = parts[2];
    const bool digits =
        !text.empty() && text.size() <= 19 &&
        std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    if (!digits) {
      throw Error(fmt::format("{}: seed \"{}\" must be a non-negative integer", spec, text));
    }
    seed = std::stoull(text);
  }
  return std::make_unique<SynthSource>(config, scenario, lighting, seed);
}

std::unique_ptr<FrameSource> open_input(const std::string& spec, const Config& config,
                                        const CaptureOptions& capture) {
  if (spec.rfind("synth:", 0) == 0) return open_synth_source(spec, config);
  CaptureOptions with_controls = capture;
  with_controls.controls = config.capture;
  return open_source(spec, with_controls);
}

}  // namespace markerservo
