#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <random>

#include "markerservo/classify/colour_adapter.hpp"
#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/classify/hsv.hpp"
#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {
namespace {

std::uint8_t encode(float linear) {
  const float x = std::clamp(linear, 0.0f, 1.0f);
  const double e = x <= 0.0031308f ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
  return static_cast<std::uint8_t>(std::lround(255.0 * e));
}

// The gains correct each channel's linear light before the class is looked up, in the
// table (classify) and in the exact test alike; gains of 1 give the calibrated classes back.
TEST(ColourLut, GainsCorrectEveryPixelBeforeItsClass) {
  const Config c = default_config();
  ColourLut lut(c.board.colours);
  const std::array<float, 3> gains{2.5f, 1.2f, 0.6f};
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> level(0, 255);
  std::vector<std::array<std::uint8_t, 3>> pixels(20000);
  std::vector<std::uint8_t> before;
  for (auto& p : pixels) {
    for (auto& x : p) x = static_cast<std::uint8_t>(level(rng));
    before.push_back(lut.classify(p[0], p[1], p[2]));
  }
  lut.set_gains(gains);
  const std::array<float, 256>& lin = srgb_to_linear_table();
  const ColourLut plain(c.board.colours);
  int differ = 0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const auto& p = pixels[i];
    const std::uint8_t b = encode(lin[p[0]] * gains[0]);
    const std::uint8_t g = encode(lin[p[1]] * gains[1]);
    const std::uint8_t r = encode(lin[p[2]] * gains[2]);
    // The exact test of the corrected pixel is the uncorrected test of the corrected values.
    ASSERT_EQ(lut.exact(p[0], p[1], p[2]), plain.exact(b, g, r)) << i;
    ASSERT_EQ(lut.classify(p[0], p[1], p[2]), lut.exact(p[0], p[1], p[2])) << i;
    differ += lut.classify(p[0], p[1], p[2]) != before[i] ? 1 : 0;
  }
  EXPECT_GT(differ, 100);  // the correction changes classes
  lut.set_gains({1, 1, 1});
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    ASSERT_EQ(lut.classify(pixels[i][0], pixels[i][1], pixels[i][2]), before[i]) << i;
  }
}

/// The board still at its home pose under evening light, rendered with `light`.
cv::Mat board_frame(const SceneRenderer& renderer, const LightChange& light, int index) {
  SceneState state = Scenario("still", 1).at(0.0);
  state.light = light;
  return renderer.render({state}, static_cast<std::uint64_t>(index));
}

struct DriftRun {
  int all_four = 0;  // frames at the end with every marker found within 1.5 px
  int wrong = 0;     // markers found more than 10 px from their truth
  std::array<float, 3> gains{1, 1, 1};
};

/// Ten frames in the preset's light, then the light's colour drifting from 6500 K to 3000 K
/// over 20 frames, then `end_frames` at 3000 K, through the fast detector with `adaptation`.
DriftRun warm_drift(ColourAdaptation adaptation, int end_frames) {
  Config c = default_config();
  c.detector.adaptation = adaptation;
  const SceneRenderer renderer(c.camera, c.board, lighting_preset("evening"), {}, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", true, c.detector});
  const FrameTruth truth = compute_truth(c.camera, c.board, Scenario("still", 1).at(0.0),
                                         Scenario("still", 1).at(0.0).T_camera_board, 0, 0.0, 0.0);
  DriftRun run;
  const int drift = 20;
  for (int i = 0; i < 10 + drift + end_frames; ++i) {
    const double tau = std::clamp((i - 10.0) / drift, 0.0, 1.0);
    const Detection d = detector->detect(board_frame(renderer, {6500 - 3500 * tau, 0, 0}, i));
    bool all = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const double e = (d.markers[k].uv - truth.markers[k].uv).norm();
      const bool found = d.markers[k].status == MarkerStatus::found;
      run.wrong += found && e > 10.0 ? 1 : 0;
      all = all && found && e <= 1.5;
    }
    if (i >= 10 + drift) run.all_four += all ? 1 : 0;
  }
  return run;
}

// Under the evening's warm lamp, light drifting to 3000 K (the camera's white balance fixed)
// darkens the blue square below its calibrated range: the calibrated classifier loses marker
// D (in 2 of the 3 frames at 3000 K: what is left of its blob is measured, the plate test at
// the measured size), the adapted one keeps all four, with no wrong identity either way.
TEST(ColourAdapter, KeepsTheBlueMarkerWhenTheLightTurnsWarm) {
  constexpr int kEnd = 3;
  const DriftRun off = warm_drift(ColourAdaptation::off, kEnd);
  const DriftRun board = warm_drift(ColourAdaptation::board, kEnd);
  EXPECT_EQ(off.wrong, 0);
  EXPECT_EQ(board.wrong, 0);
  EXPECT_LT(off.all_four, kEnd) << "the calibrated ranges should lose a marker at 3000 K";
  EXPECT_EQ(board.all_four, kEnd);
}

/// An adapter with its reference taken on `frame`, whose board is at `uv`.
ColourAdapter referenced(const Config& c, const cv::Mat& frame,
                         const std::array<Eigen::Vector2d, 4>& uv, ColourLut& lut) {
  ColourAdapter adapter(c.board, c.detector);
  for (int i = 0; i < ColourAdapter::kReferenceFrames; ++i) {
    EXPECT_TRUE(adapter.update(frame, uv, {30, 30, 30, 30}, {true, true, true, true}, lut));
  }
  EXPECT_TRUE(adapter.has_reference());
  return adapter;
}

std::array<Eigen::Vector2d, 4> board_uv(const Config& c) {
  const FrameTruth t = compute_truth(c.camera, c.board, Scenario("still", 1).at(0.0),
                                     Scenario("still", 1).at(0.0).T_camera_board, 0, 0.0, 0.0);
  std::array<Eigen::Vector2d, 4> uv;
  for (std::size_t k = 0; k < 4; ++k) uv[k] = t.markers[k].uv;
  return uv;
}

// Measured on the room instead of the board (the positions 120 px off), the colours ask for
// a correction that would put no square in its range: it is never taken.
TEST(ColourAdapter, NeverFollowsTheBackground) {
  const Config c = default_config();
  const SceneRenderer renderer(c.camera, c.board, lighting_preset("afternoon"), {}, 1);
  const cv::Mat frame = board_frame(renderer, {}, 0);
  ColourLut lut(c.board.colours);
  std::array<Eigen::Vector2d, 4> uv = board_uv(c);
  ColourAdapter adapter = referenced(c, frame, uv, lut);
  for (Eigen::Vector2d& p : uv) p += Eigen::Vector2d(120, 60);
  for (int i = 0; i < 30; ++i) {
    EXPECT_TRUE(adapter.update(frame, uv, {30, 30, 30, 30}, {true, true, true, true}, lut));
  }
  EXPECT_EQ(lut.gains(), (std::array<float, 3>{1, 1, 1}));
}

// Two stops darker, the board asks for gains of about 4; with max_gain 2 none exceeds 2, and
// a board measured in its reference light needs no correction at all.
TEST(ColourAdapter, GainsStayWithinTheirBound) {
  Config c = default_config();
  c.detector.max_gain = 2.0;
  const SceneRenderer renderer(c.camera, c.board, lighting_preset("morning"), {}, 1);
  const cv::Mat frame = board_frame(renderer, {}, 0);
  ColourLut lut(c.board.colours);
  const std::array<Eigen::Vector2d, 4> uv = board_uv(c);
  ColourAdapter adapter = referenced(c, frame, uv, lut);
  EXPECT_EQ(lut.gains(), (std::array<float, 3>{1, 1, 1}));
  const cv::Mat dark = board_frame(renderer, {6500, -2.0, 0}, 1);
  for (int i = 0; i < 20; ++i) {
    static_cast<void>(adapter.update(dark, uv, {30, 30, 30, 30}, {true, true, true, true}, lut));
  }
  for (float g : lut.gains()) {
    EXPECT_GT(g, 1.5f);
    EXPECT_LE(g, 2.0f + 1e-5f);
  }
  adapter.reset(lut);
  EXPECT_FALSE(adapter.has_reference());
  EXPECT_EQ(lut.gains(), (std::array<float, 3>{1, 1, 1}));
}

}  // namespace
}  // namespace markerservo
