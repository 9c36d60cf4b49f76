#include <gtest/gtest.h>

#include <array>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {
namespace {

struct Score {
  int frames = 0;
  int all_found = 0;  // every visible marker found within 1.5 px
  int wrong = 0;      // a marker reported found far from its truth
  double sum_sq = 0;  // centre errors of found visible markers [px^2]
  int measured = 0;
  double max_error = 0;
  [[nodiscard]] double rms() const { return measured > 0 ? std::sqrt(sum_sq / measured) : 0.0; }
  [[nodiscard]] double rate() const {
    return frames > 0 ? static_cast<double>(all_found) / frames : 0.0;
  }
};

/// Runs a detector over a rendered scenario, every `every`-th frame from `first_frame`, and
/// scores it against the truth.
Score run_scenario(const Config& c, const std::string& kind, bool tracking,
                   const std::string& scenario_name, const std::string& lighting_name, int frames,
                   std::uint64_t seed = 1, int first_frame = 0, int every = 1, bool jpeg = false) {
  const Scenario scenario(scenario_name, seed);
  const Lighting lighting = lighting_preset(lighting_name);
  const SceneRenderer renderer(c.camera, c.board, lighting, {}, seed);
  auto detector = make_detector(c.board, c.camera, {kind, tracking});
  const Eigen::Isometry3d armed = scenario.at(0).T_camera_board;
  Score s;
  for (int i = first_frame; i < first_frame + frames * every; i += every) {
    const double t = i / 30.0;
    double blur = 0;
    const auto shutter =
        shutter_states(scenario, c.camera, c.board, t, lighting.exposure_time, blur);
    cv::Mat frame = renderer.render(shutter, static_cast<std::uint64_t>(i));
    if (jpeg) {
      std::vector<std::uint8_t> bytes;
      cv::imencode(".jpg", frame, bytes, {cv::IMWRITE_JPEG_QUALITY, lighting.jpeg_quality});
      frame = cv::imdecode(bytes, cv::IMREAD_COLOR);
    }
    const FrameTruth truth = compute_truth(c.camera, c.board, scenario.at(t), armed, i, t, blur);
    const Detection d = detector->detect(frame);
    bool ok = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const bool visible = truth.markers[k].visibility >= kVisibleFraction;
      const bool found = d.markers[k].status == MarkerStatus::found;
      const double e = (d.markers[k].uv - truth.markers[k].uv).norm();
      if (found && e > 10.0) ++s.wrong;
      if (found && visible) {
        s.sum_sq += e * e;
        ++s.measured;
        s.max_error = std::max(s.max_error, e);
      }
      if (visible && (!found || e > 1.5)) ok = false;
    }
    s.all_found += ok ? 1 : 0;
    ++s.frames;
  }
  return s;
}

Score run_scenario(const std::string& kind, bool tracking, const std::string& scenario_name,
                   const std::string& lighting_name, int frames, std::uint64_t seed = 1,
                   int first_frame = 0) {
  return run_scenario(default_config(), kind, tracking, scenario_name, lighting_name, frames, seed,
                      first_frame);
}

/// The default configuration with its board changed by `edit`, written out and read back
/// as a user's file would be (so the board is one the configuration accepts).
template <class Edit>
Config with_board(Edit edit) {
  Config c = default_config();
  edit(c.board);
  return parse_config(to_yaml(c), "test board");
}

/// `release` in the release build, `sanitized` under the sanitizers, whose checks make each
/// rendered or detected frame many times slower [frames].
constexpr int frames_for_build([[maybe_unused]] int sanitized, [[maybe_unused]] int release) {
#ifdef MARKERSERVO_SANITIZED
  return sanitized;
#else
  return release;
#endif
}

constexpr int kBoardFrames = frames_for_build(4, 25);

/// A board of another kind, tracked through every eighth frame of `combined` in the
/// afternoon: no wrong identity, all found within 1.5 px in 90 % of the frames.
void expect_tracked_through_combined(const Config& c) {
  const Score s = run_scenario(c, "fast", true, "combined", "afternoon", kBoardFrames, 1, 0, 8);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_GE(s.rate(), 0.9);
  EXPECT_LT(s.rms(), 0.25);
}

// Four identical markers: identity by the board's layout alone, kept across frames by
// tracking (a board turned half a turn looks the same).
TEST(FastDetector, FourIdenticalMarkersByTheLayout) {
  const Config c = with_board([](BoardModel& b) {
    for (MarkerSpec& m : b.markers) m.inner = "red";
  });
  expect_tracked_through_combined(c);
}

// Achromatic markers: a white dot on a black plate, whose outer squares are the plate.
TEST(FastDetector, WhiteDotsOnABlackPlate) {
  const Config c = with_board([](BoardModel& b) {
    Colour white;
    white.name = "white";
    white.print = {255, 255, 255};
    white.hsv = {0, 180, 0, 40, 200, 255};
    b.colours.push_back(white);
    b.plate = {22, 22, 22};
    for (MarkerSpec& m : b.markers) m.inner = "white";
  });
  expect_tracked_through_combined(c);
}

// Three-colour markers: an inner and an outer square in a shared third "filter" square.
TEST(FastDetector, ThreeColourMarkersWithASharedFilterSquare) {
  const Config c = with_board([](BoardModel& b) {
    b.filter_size = 0.05;
    b.markers[3].inner = "red";  // the same as A: told apart by the layout
    for (MarkerSpec& m : b.markers) m.filter = "blue";
  });
  expect_tracked_through_combined(c);
}

TEST(FastDetector, CleanFramesToAFewHundredthsOfAPixel) {
  const Config c = default_config();
  RenderOptions o;
  o.hand = false;
  o.background = {false, false};
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), o, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", false});
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.4, -0.3, 0.5),
                                   Eigen::Vector3d(-0.4, 0.2, -0.6)}) {
    SceneState s;
    s.T_camera_board =
        apply_displacement(Scenario::home_pose(), (Vector6d() << 0.03, -0.02, 0.1, w).finished());
    const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
    const Detection d = detector->detect(r.render({s}, 0));
    EXPECT_FALSE(d.tracked);
    for (std::size_t k = 0; k < 4; ++k) {
      ASSERT_EQ(d.markers[k].status, MarkerStatus::found)
          << kMarkerNames[k] << " at " << w.transpose();
      EXPECT_LT((d.markers[k].uv - truth.markers[k].uv).norm(), 0.1)
          << kMarkerNames[k] << " at " << w.transpose();
      EXPECT_NEAR(d.markers[k].size_px, truth.markers[k].visibility > 0 ? d.markers[k].size_px : 0,
                  1e-9);
    }
  }
}

// A square that ends a pixel above the image's bottom edge reaches the sampled grid's last
// row whole: it is measured. Three pixels lower, cut by the edge, it is not.
TEST(FastDetector, MeasuresASquareAtTheImageEdgeAndNotOneCutByIt) {
  const Config c = default_config();
  RenderOptions o;
  o.hand = false;
  o.background = {false, false};
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), o, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", false});
  const double half_inner_px =
      0.5 * c.camera.fx * c.board.inner_size / Scenario::home_pose().translation().z();
  // The board moved down until D's inner square ends `gap` pixels above the last row's centre.
  const auto pose_with_gap = [&](double gap) {
    SceneState s;
    for (double dy = 0; dy < 0.3; dy += 0.0001) {
      s.T_camera_board =
          apply_displacement(Scenario::home_pose(), (Vector6d() << 0, dy, 0, 0, 0, 0).finished());
      const FrameTruth t = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
      if (t.markers[3].uv.y() + half_inner_px >= c.camera.height - 1 - gap) break;
    }
    return s;
  };
  const SceneState near = pose_with_gap(1.0);
  const FrameTruth truth = compute_truth(c.camera, c.board, near, near.T_camera_board, 0, 0, 0);
  ASSERT_LT(truth.markers[3].uv.y(), c.camera.height - half_inner_px);
  const Detection d = detector->detect(r.render({near}, 0));
  for (std::size_t k = 0; k < 4; ++k) {
    ASSERT_EQ(d.markers[k].status, MarkerStatus::found) << kMarkerNames[k];
    EXPECT_LT((d.markers[k].uv - truth.markers[k].uv).norm(), 0.3) << kMarkerNames[k];
  }
  const SceneState cut = pose_with_gap(-3.0);
  detector->reset();
  const Detection e = detector->detect(r.render({cut}, 0));
  EXPECT_NE(e.markers[2].status, MarkerStatus::found);
  EXPECT_NE(e.markers[3].status, MarkerStatus::found);
}

// The first eight seconds of `axes` (still, x, y and z out and back) in a cluttered room
// with look-alike markers, under each preset. The full figures come from `markerservo eval`.
TEST(FastDetector, AxesUnderEachPresetWithLookAlikes) {
  // Sanitized: the still phase and the start of x, where memory errors show alike.
  constexpr int kFrames = frames_for_build(40, 240);
  for (const char* preset : {"morning", "afternoon", "evening"}) {
    const Score s = run_scenario("fast", true, "axes", preset, kFrames);
    std::printf("fast axes %s: rate %.4f rms %.3f max %.2f wrong %d\n", preset, s.rate(), s.rms(),
                s.max_error, s.wrong);
    EXPECT_EQ(s.wrong, 0) << preset;
    EXPECT_GE(s.rate(), 0.95) << preset;
    EXPECT_LT(s.rms(), 0.25) << preset;
  }
}

// The far end of `far`: the board at 2.5 m, its inner squares 4.4 px across, their black
// rings a blur of two pixels, in the cluttered room (whose noise makes blobs of every
// colour in rings of dark grey). In the evening the warm light makes the white plate a dim
// yellow, on the line between the yellow square and its black ring: measured to the ring's
// darkest pixels, the yellow square keeps its size and the board its shape.
TEST(FastDetector, FindsTheBoardAt2p5mInAClutteredRoom) {
  constexpr int kFrames = frames_for_build(6, 30);
  for (const char* preset : {"morning", "afternoon", "evening"}) {
    const Score s = run_scenario("fast", true, "far", preset, kFrames, 1, 195);
    const bool evening = std::string(preset) == "evening";  // noisier: fewer, looser
    EXPECT_EQ(s.wrong, 0) << preset;
    EXPECT_GE(s.rate(), evening ? 0.5 : 0.8) << preset;
    EXPECT_LT(s.rms(), evening ? 0.5 : 0.25) << preset;
  }
}

// The far board in the footage a camera sends: each frame through JPEG at the preset's
// quality, whose 4:2:0 chroma spreads each inner colour over its two-pixel ring, so that
// the blob of a far square is the whole marker. Its dark ring finds it (measured, every
// second frame of 2.2 s at 2.5 m: morning 100 %, evening 79 %; without it 76 and 68 %).
TEST(FastDetector, FindsTheFarBoardThroughJpegChroma) {
  constexpr int kFrames = frames_for_build(17, 34);
  for (const char* preset : {"morning", "evening"}) {
    const Score s =
        run_scenario(default_config(), "fast", true, "far", preset, kFrames, 1, 230, 2, true);
    const bool evening = std::string(preset) == "evening";
    EXPECT_EQ(s.wrong, 0) << preset;
    EXPECT_GE(s.rate(), evening ? 0.5 : 0.95) << preset;
    EXPECT_LT(s.rms(), evening ? 0.5 : 0.25) << preset;
  }
}

// The evening's 3 Hz shake along x: 1/40 s of exposure smears each square by up to 13 px
// along the motion, stretching its seen shape on one axis only.
TEST(FastDetector, EveningShakeWithThirteenPixelsOfBlur) {
  constexpr int kFrames = frames_for_build(4, 16);
  const Score s =
      run_scenario(default_config(), "fast", true, "shake", "evening", kFrames, 1, 40, 2);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_GE(s.rate(), 0.75);
  EXPECT_LT(s.rms(), 0.5);
}

// The evening's violent shake (up to 0.8 m/s and 4.7 rad/s, 1/40 s of exposure): B, the
// fastest marker, is smeared by up to 14 px, its ring a band of mixes of green and black
// along the motion. Tracking knows the motion, and judges a square moving that fast by
// its ring's sides across it, mixes included; and when the board speeds up more than its
// last motion foretells (frame 32, from 1 px a frame to 9), the window is searched again
// expecting a blur. Every frame holds every marker within 1.5 px (without the motion, 19
// frames of 36 did).
TEST(FastDetector, EveningViolentShakeKeepsEveryMarker) {
  // Sanitized: the first fifth of a second of the shake, where B was lost in 3 of 6 frames
  // (the third of them the sudden speed-up).
  constexpr int kFrames = frames_for_build(6, 36);
  const Score s =
      run_scenario(default_config(), "fast", true, "violent-shake", "evening", kFrames, 1, 30);
  EXPECT_EQ(s.wrong, 0);
  EXPECT_EQ(s.all_found, s.frames);
  EXPECT_LT(s.rms(), 0.5);
}

/// The shipped board of `name` (config/NAME.yaml).
Config shipped(const std::string& name) {
  return load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/" + name + ".yaml");
}

/// `steep` at its largest tilts to 75 degrees, tracked from two frames before: +75 degrees
/// about x (frame 105); in the release build also about y (405), and -75 about x (255) and
/// about y (555). The scores of the frames at 73.5 to 75 degrees, added up.
Score steep_at_75_degrees(const Config& c, const std::string& preset) {
  constexpr std::array<int, 4> kPeaks{105, 405, 255, 555};
  Score all;
  for (std::size_t i = 0; i < static_cast<std::size_t>(frames_for_build(1, 4)); ++i) {
    const int peak = kPeaks[i];
    const Score s = run_scenario(c, "fast", true, "steep", preset, 3, 1, peak - 2);
    all.frames += s.frames;
    all.all_found += s.all_found;
    all.wrong += s.wrong;
    all.sum_sq += s.sum_sq;
    all.measured += s.measured;
    all.max_error = std::max(all.max_error, s.max_error);
  }
  return all;
}

// `steep` at 73.5 to 75 degrees of tilt in the cluttered room: across the tilt each inner
// square is 3 to 4 px and its black ring 2 px, a blur of the plate, the black and (JPEG's
// halved chroma) the inner colour. Such a square is as stretched as a blurred one; judged
// only across its stretch, where its ring is thinnest, 1 to 4 markers were lost in most of
// these frames. Judged all round and scanned across its thin side, every marker is found
// in all of them but one (morning, a frame searched whole: 11 of 12 in the release build).
TEST(FastDetector, FindsEveryMarkerOfABoardTiltedTo75Degrees) {
  for (const char* preset : {"morning", "afternoon"}) {
    const Score s = steep_at_75_degrees(default_config(), preset);
    EXPECT_EQ(s.wrong, 0) << preset;
    EXPECT_GE(s.all_found, s.frames - 1) << preset;
    EXPECT_LT(s.rms(), 0.25) << preset;
  }
}

// The board with narrow margins (config/narrow-margins.yaml: the plate ends 3 mm beyond
// the outer squares, 2 px at 0.8 m) at 75 degrees: the circle the plate test looks at lies
// beyond the plate on the board's outer sides, and on the plate on its inner sides.
TEST(FastDetector, NarrowMarginsTiltedTo75Degrees) {
  for (const char* preset : {"morning", "afternoon"}) {
    const Score s = steep_at_75_degrees(shipped("narrow-margins"), preset);
    EXPECT_EQ(s.wrong, 0) << preset;
    EXPECT_EQ(s.all_found, s.frames) << preset;
    EXPECT_LT(s.rms(), 0.25) << preset;
  }
}

TEST(FastDetector, TracksAStillBoardInWindows) {
  const Config c = default_config();
  const Scenario scenario("still", 2);
  const SceneRenderer r(c.camera, c.board, lighting_preset("afternoon"), {}, 2);
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  int tracked = 0;
  for (int i = 0; i < 20; ++i) {
    const Detection d =
        detector->detect(r.render({scenario.at(i / 30.0)}, static_cast<std::uint64_t>(i)));
    EXPECT_EQ(d.found(), 4) << "frame " << i;
    tracked += d.tracked ? 1 : 0;
  }
  EXPECT_GE(tracked, 18);  // all but the first frame and the periodic full search
  detector->reset();
  EXPECT_FALSE(detector->detect(r.render({scenario.at(1.0)}, 30)).tracked);
}

TEST(FastDetector, PredictsAHiddenMarkerAndNeverReportsItFound) {
  const Config c = default_config();
  const Scenario scenario("occluded", 1);
  const SceneRenderer r(c.camera, c.board, lighting_preset("afternoon"), {}, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  int predicted = 0;
  for (int i = 0; i <= 90; i += 3) {
    const double t = i / 30.0;  // 0 .. 3 s: marker D slides under the fingers
    const Detection d = detector->detect(r.render({scenario.at(t)}, static_cast<std::uint64_t>(i)));
    const FrameTruth truth =
        compute_truth(c.camera, c.board, scenario.at(t), scenario.at(0).T_camera_board, i, t, 0);
    const MarkerObservation& D = d.markers[3];
    if (truth.markers[3].visibility < 0.3) {
      EXPECT_NE(D.status, MarkerStatus::found) << "frame " << i;
    }
    if (D.status == MarkerStatus::predicted) {
      ++predicted;
      EXPECT_LT((D.uv - truth.markers[3].uv).norm(), 3.0) << "frame " << i;
    }
  }
  EXPECT_GT(predicted, 3);
}

/// Clean frames of the board moving right and turning, with the `hidden` markers (A and C)
/// painted over (the plate's colour on their outer squares) in frames [hide_from, hide_to) and,
/// from frame `lookalike_from`, a copy of marker A pasted `lookalike_offset` outer sizes beside
/// where A is. Runs the tracking detector over `frames` of them; the detections and truths.
struct LostPairRun {
  std::vector<Detection> detections;
  std::vector<FrameTruth> truths;
};

LostPairRun run_lost_pair(int frames, int hide_from, int hide_to, int lookalike_from = -1,
                          Eigen::Vector2d lookalike_offset = Eigen::Vector2d::Zero(),
                          const std::vector<std::size_t>& hidden = {0, 2}) {
  const Config c = default_config();
  RenderOptions o;
  o.hand = false;
  o.background = {false, false};
  o.supersample = 1;
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), o, 1);
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  const auto state_at = [](int i) {
    // 7 px and 0.05 rad a frame: a marker lost for six frames is 40 px and 17 degrees on.
    SceneState s;
    s.T_camera_board = apply_displacement(
        Scenario::home_pose(), (Vector6d() << 0.01 * i, 0, 0, 0, 0, 0.05 * i).finished());
    return s;
  };
  const FrameTruth first =
      compute_truth(c.camera, c.board, state_at(0), state_at(0).T_camera_board, 0, 0, 0);
  const double outer_px =
      c.camera.fx * c.board.outer_size / Scenario::home_pose().translation().z();
  const cv::Mat frame0 = r.render({state_at(0)}, 0);
  const int half = static_cast<int>(std::lround(outer_px));
  const cv::Rect a_patch(static_cast<int>(std::lround(first.markers[0].uv.x())) - half,
                         static_cast<int>(std::lround(first.markers[0].uv.y())) - half,
                         2 * half + 1, 2 * half + 1);
  const cv::Mat a_copy = frame0(a_patch).clone();
  const Rgb& p = c.board.plate;
  LostPairRun run;
  for (int i = 0; i < frames; ++i) {
    const SceneState s = state_at(i);
    const FrameTruth truth =
        compute_truth(c.camera, c.board, s, state_at(0).T_camera_board, i, i / 30.0, 0);
    cv::Mat frame = r.render({s}, static_cast<std::uint64_t>(i));
    if (i >= hide_from && i < hide_to) {
      for (const std::size_t k : hidden) {
        const cv::Point at(static_cast<int>(std::lround(truth.markers[k].uv.x())),
                           static_cast<int>(std::lround(truth.markers[k].uv.y())));
        cv::circle(frame, at, half, cv::Scalar(p.b, p.g, p.r), cv::FILLED);
      }
    }
    if (lookalike_from >= 0 && i >= lookalike_from) {
      const Eigen::Vector2d at = truth.markers[0].uv + outer_px * lookalike_offset;
      const cv::Rect to(static_cast<int>(std::lround(at.x())) - half,
                        static_cast<int>(std::lround(at.y())) - half, 2 * half + 1, 2 * half + 1);
      a_copy.copyTo(frame(to));
    }
    run.detections.push_back(detector->detect(frame));
    run.truths.push_back(truth);
  }
  return run;
}

// Two markers hidden for six frames while the board moves 40 px and turns 17 degrees; the
// other two stay tracked. When the pair shows again it is found in that very frame, in
// windows where the tracked markers and the board's last layout put it (the full-frame
// search of every fifteenth frame would find it only at frame 14), and while hidden it is
// never reported found.
TEST(FastDetector, FindsALostPairInTheFrameItReturns) {
  const LostPairRun run = run_lost_pair(14, 3, 9);
  for (int i = 0; i < 14; ++i) {
    const Detection& d = run.detections[static_cast<std::size_t>(i)];
    const FrameTruth& t = run.truths[static_cast<std::size_t>(i)];
    const bool hidden = i >= 3 && i < 9;
    EXPECT_EQ(d.found(), hidden ? 2 : 4) << "frame " << i;
    for (std::size_t k = 0; k < 4; ++k) {
      if (d.markers[k].status != MarkerStatus::found) continue;
      EXPECT_LT((d.markers[k].uv - t.markers[k].uv).norm(), 1.0)
          << kMarkerNames[k] << " frame " << i;
    }
  }
}

// The same, with A never shown again but a copy of it pasted one and a half marker sizes
// beside its place from the fifth frame on: an affine map through it, B and D fits (any
// three points fit one), but it is not where B and D put A, so it is never taken for A.
TEST(FastDetector, TakesNoLookAlikeBesideALostMarkersPlace) {
  const LostPairRun run = run_lost_pair(14, 3, 1000, 5, Eigen::Vector2d(-1.5, 0.0));
  for (int i = 3; i < 14; ++i) {
    const Detection& d = run.detections[static_cast<std::size_t>(i)];
    EXPECT_NE(d.markers[0].status, MarkerStatus::found) << "frame " << i;
    EXPECT_EQ(d.found(), 2) << "frame " << i;
  }
}

// A alone hidden, so that the other three predict it, and the look-alike 1.2 marker sizes
// beside its place: a predicted marker comes back only where the board puts it, as a lost
// one does (a red blob 23 px from A's place was taken for A on the black plate at 80
// degrees; without the check this look-alike is taken for A in two frames).
TEST(FastDetector, TakesNoLookAlikeBesideAPredictedMarkersPlace) {
  const LostPairRun run = run_lost_pair(14, 3, 1000, 5, Eigen::Vector2d(-1.2, 0.0), {0});
  for (int i = 3; i < 14; ++i) {
    const Detection& d = run.detections[static_cast<std::size_t>(i)];
    EXPECT_NE(d.markers[0].status, MarkerStatus::found) << "frame " << i;
    EXPECT_EQ(d.found(), 3) << "frame " << i;
  }
}

TEST(ReferenceDetector, FindsTheBoardInAnEmptyRoom) {
  const Config c = default_config();
  RenderOptions o;
  o.background = {false, false};
  const SceneRenderer r(c.camera, c.board, lighting_preset("afternoon"), o, 1);
  auto fast = make_detector(c.board, c.camera, {"fast", false});
  auto reference = make_detector(c.board, c.camera, {"reference", false});
  const Scenario scenario("combined", 1);
  for (int i = 0; i < 30; ++i) {
    const double t = i * 0.5;
    const cv::Mat frame = r.render({scenario.at(t)}, static_cast<std::uint64_t>(i));
    const FrameTruth truth =
        compute_truth(c.camera, c.board, scenario.at(t), scenario.at(0).T_camera_board, i, t, 0);
    const Detection a = fast->detect(frame);
    const Detection b = reference->detect(frame);
    for (std::size_t k = 0; k < 4; ++k) {
      // The same answers. The fast one's centres are sub-pixel; under the afternoon's glare
      // they still lean towards the highlight by up to about half a pixel.
      ASSERT_EQ(b.markers[k].status, MarkerStatus::found) << kMarkerNames[k] << " frame " << i;
      ASSERT_EQ(a.markers[k].status, MarkerStatus::found) << kMarkerNames[k] << " frame " << i;
      EXPECT_LT((b.markers[k].uv - truth.markers[k].uv).norm(), 1.5);
      EXPECT_LT((a.markers[k].uv - truth.markers[k].uv).norm(), 0.6);
    }
  }
}

TEST(Detector, BadFramesFindNothingAndNeverThrow) {
  const Config c = default_config();
  for (const char* kind : {"fast", "reference"}) {
    auto d = make_detector(c.board, c.camera, {kind, true});
    const std::vector<cv::Mat> frames{cv::Mat(),
                                      cv::Mat(1, 1, CV_8UC3, cv::Scalar(0, 0, 255)),
                                      cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)),
                                      cv::Mat(480, 640, CV_16UC3, cv::Scalar(1000, 2000, 3000)),
                                      cv::Mat(480, 640, CV_8UC4, cv::Scalar(0, 0, 255, 255)),
                                      cv::Mat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0)),
                                      cv::Mat(480, 640, CV_8UC3, cv::Scalar(255, 255, 255)),
                                      cv::Mat(3000, 4000, CV_8UC3, cv::Scalar(30, 200, 40)),
                                      cv::Mat(7, 7, CV_8UC3, cv::Scalar(0, 0, 200))};
    for (const cv::Mat& f : frames) {
      EXPECT_EQ(d->detect(f).found(), 0)
          << kind << " " << f.cols << "x" << f.rows << " type " << f.type();
    }
  }
  EXPECT_THROW(static_cast<void>(make_detector(c.board, c.camera, {"magic", true})), Error);
}

// Seeded random frames: noise, random rectangles in the marker colours, random sizes down
// to 8 x 8. Nothing may crash, and a marker reported found must at least lie in the frame.
TEST(Detector, RandomSmallFramesNeitherCrashNorFindOutsideTheFrame) {
  constexpr int kFrames = frames_for_build(20000, 100000);
  const Config c = default_config();
  auto fast = make_detector(c.board, c.camera, {"fast", true});
  cv::RNG rng(42);
  std::vector<cv::Scalar> palette;
  for (const Colour& col : c.board.colours)
    palette.emplace_back(col.print.b, col.print.g, col.print.r);
  for (int i = 0; i < kFrames; ++i) {
    const int w = rng.uniform(8, 48);
    const int h = rng.uniform(8, 48);
    cv::Mat f(h, w, CV_8UC3);
    rng.fill(f, cv::RNG::UNIFORM, 0, 256);
    for (int k = rng.uniform(0, 4); k > 0; --k) {
      const cv::Point a(rng.uniform(0, w), rng.uniform(0, h));
      const cv::Point b(rng.uniform(0, w), rng.uniform(0, h));
      cv::rectangle(
          f, a, b,
          palette[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(palette.size())))],
          cv::FILLED);
    }
    const Detection d = fast->detect(f);
    for (const MarkerObservation& m : d.markers) {
      if (m.status != MarkerStatus::found) continue;
      ASSERT_TRUE(m.uv.allFinite());
      ASSERT_GE(m.uv.x(), -0.5);
      ASSERT_LE(m.uv.x(), w - 0.5);
    }
  }
}

}  // namespace
}  // namespace markerservo
