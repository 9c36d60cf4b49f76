#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"
#include "support/error_of.hpp"
#include "support/tag_scenes.hpp"

namespace markerservo {
namespace {

/// config/apriltag-board.yaml with the tags of `family`.
Config apriltag_config(AprilTagFamily family = AprilTagFamily::tag36h11) {
  Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/apriltag-board.yaml");
  c.board.family = family;
  return c;
}

constexpr std::array<AprilTagFamily, 2> kFamilies{AprilTagFamily::tag36h11,
                                                  AprilTagFamily::tagStandard41h12};

TEST(AprilTagDetector, FindsEachTagAtItsProjectedCentre) {
  for (const AprilTagFamily family : kFamilies) {
    const Config c = apriltag_config(family);
    const SceneRenderer r = test::tag_renderer(c, c.board);
    auto detector = make_detector(c.board, c.camera, {"fast", false});
    for (const Eigen::Vector3d& w : test::kTagTurns) {
      const SceneState s = test::tag_pose(w);
      const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
      const Detection d = detector->detect(r.render({s}, 0));
      EXPECT_FALSE(d.tracked);
      for (std::size_t k = 0; k < 4; ++k) {
        const std::string where = fmt::format("{} {} at {} {} {}", enum_name(family),
                                              kMarkerNames[k], w.x(), w.y(), w.z());
        ASSERT_EQ(d.markers[k].status, MarkerStatus::found) << where;
        EXPECT_LT((d.markers[k].uv - truth.markers[k].uv).norm(), 0.1) << where;
        // The tag's side as printed, as the depth estimates take it: about f * outer_size / z.
        const double z = (s.T_camera_board * c.board.marker_points()[k]).z();
        const double side = c.camera.fx * c.board.outer_size / z;
        EXPECT_NEAR(d.markers[k].size_px, side, 0.35 * side) << where;
      }
    }
  }
}

TEST(AprilTagDetector, TracksAStillBoardInAWindowAndSearchesTheFrameWithoutTracking) {
  const Config c = apriltag_config();
  const SceneRenderer r = test::tag_renderer(c, c.board);
  const cv::Mat frame = r.render({test::tag_pose(test::kTagTurns[1])}, 0);
  auto tracking = make_detector(c.board, c.camera, {"fast", true});
  const Detection first = tracking->detect(frame);
  const Detection second = tracking->detect(frame);
  EXPECT_EQ(first.found(), 4);
  EXPECT_FALSE(first.tracked);
  EXPECT_EQ(second.found(), 4);
  EXPECT_TRUE(second.tracked);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_LT((first.markers[k].uv - second.markers[k].uv).norm(), 0.02) << kMarkerNames[k];
  }
  auto alone = make_detector(c.board, c.camera, {"fast", false});
  static_cast<void>(alone->detect(frame));
  EXPECT_FALSE(alone->detect(frame).tracked);
  // An unusable frame finds nothing and forgets the board.
  EXPECT_EQ(tracking->detect(cv::Mat()).found(), 0);
  EXPECT_EQ(tracking->detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))).found(), 0);
  EXPECT_FALSE(tracking->detect(frame).tracked);
}

TEST(AprilTagDetector, OtherIdsAnotherFamilyOrAMirroredBoardAreNotTheBoard) {
  const Config c = apriltag_config();
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  BoardModel other_ids = c.board;
  for (std::size_t k = 0; k < 4; ++k) other_ids.markers[k].id = static_cast<int>(k) + 4;
  BoardModel other_family = c.board;
  other_family.family = AprilTagFamily::tagStandard41h12;
  BoardModel aruco = c.board;
  aruco.kind = BoardKind::aruco;
  aruco.dictionary = ArucoDictionary::apriltag_36h10;
  BoardModel swapped = c.board;
  std::swap(swapped.markers[0].id, swapped.markers[1].id);
  const SceneRenderer own = test::tag_renderer(c, c.board);
  for (const Eigen::Vector3d& w : {test::kTagTurns[0], test::kTagTurns[2]}) {
    const SceneState s = test::tag_pose(w);
    EXPECT_EQ(detector->detect(test::tag_renderer(c, other_ids).render({s}, 0)).found(), 0);
    EXPECT_EQ(detector->detect(test::tag_renderer(c, other_family).render({s}, 0)).found(), 0);
    EXPECT_EQ(detector->detect(test::tag_renderer(c, aruco).render({s}, 0)).found(), 0);
    // The board seen in a mirror: its codes read backwards are none of the family's ids.
    const cv::Mat frame = own.render({s}, 0);
    ASSERT_EQ(detector->detect(frame).found(), 4);
    for (const int flip : {0, 1}) {
      cv::Mat mirrored;
      cv::flip(frame, mirrored, flip);
      EXPECT_EQ(detector->detect(mirrored).found(), 0) << "flip " << flip;
    }
    // Tags A and B swapped: each is found where the other one's square is.
    const Detection d = detector->detect(test::tag_renderer(c, swapped).render({s}, 0));
    const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
    ASSERT_EQ(d.found(), 4);
    EXPECT_LT((d.markers[0].uv - truth.markers[1].uv).norm(), 0.1);
    EXPECT_LT((d.markers[1].uv - truth.markers[0].uv).norm(), 0.1);
  }
}

// A covered tag is predicted from the other three (the homography of their corners), near
// its true place, and never reported found; for both families, whose found squares differ.
TEST(AprilTagDetector, ACoveredTagIsPredictedFromTheOtherThree) {
  for (const AprilTagFamily family : kFamilies) {
    const Config c = apriltag_config(family);
    const SceneRenderer r = test::tag_renderer(c, c.board);
    const SceneState s = test::tag_pose(test::kTagTurns[1]);
    const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
    auto detector = make_detector(c.board, c.camera, {"fast", true});
    const cv::Mat clear = r.render({s}, 0);
    ASSERT_EQ(detector->detect(clear).found(), 4);
    for (std::size_t covered = 0; covered < 4; ++covered) {
      const std::string what = fmt::format("{} {}", enum_name(family), kMarkerNames[covered]);
      cv::Mat frame = clear.clone();
      const Eigen::Vector2d at = truth.markers[covered].uv;
      const double half =
          0.8 * c.camera.fx * c.board.outer_size / s.T_camera_board.translation().z();
      cv::rectangle(frame, cv::Point2d(at.x() - half, at.y() - half),
                    cv::Point2d(at.x() + half, at.y() + half), cv::Scalar(128, 128, 128),
                    cv::FILLED);
      // Tracked from the clear frame, then searched afresh: the same answer.
      for (int pass = 0; pass < 2; ++pass) {
        const Detection d = detector->detect(frame);
        EXPECT_EQ(d.found(), 3) << what;
        EXPECT_EQ(d.markers[covered].status, MarkerStatus::predicted) << what;
        EXPECT_LT((d.markers[covered].uv - truth.markers[covered].uv).norm(), 0.5) << what;
        EXPECT_EQ(d.markers[covered].size_px, 0.0);
      }
      ASSERT_EQ(detector->detect(clear).found(), 4);
    }
  }
}

// Noise of small shapes: nothing of the board, never a throw or a crash. A view into a larger
// frame finds the board where it is in the view. (libapriltag reads a tracking window, a view
// of the grey frame, through its stride: TracksAStillBoard... checks that.)
TEST(AprilTagDetector, NoiseFindsNothingAndAViewOfAFrameFindsTheBoardInIt) {
  const Config c = apriltag_config();
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  cv::RNG rng(42);
  for (const cv::Size size :
       {cv::Size(8, 8), cv::Size(13, 9), cv::Size(640, 31), cv::Size(7, 480), cv::Size(640, 480)}) {
    cv::Mat noise(size, CV_8UC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    EXPECT_EQ(detector->detect(noise).found(), 0) << size;
  }
  const SceneState s = test::tag_pose(test::kTagTurns[1]);
  const cv::Mat frame = test::tag_renderer(c, c.board).render({s}, 0);
  const cv::Rect part(40, 30, frame.cols - 80, frame.rows - 60);
  const Detection whole = make_detector(c.board, c.camera, {"fast", false})->detect(frame);
  const Detection view = make_detector(c.board, c.camera, {"fast", false})->detect(frame(part));
  ASSERT_EQ(whole.found(), 4);
  ASSERT_EQ(view.found(), 4);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_LT((view.markers[k].uv + Eigen::Vector2d(part.x, part.y) - whole.markers[k].uv).norm(),
              0.02)
        << kMarkerNames[k];
  }
}

TEST(AprilTagDetector, ABoardBuiltInCodeWithABadIdIsAnError) {
  const Config c = apriltag_config();
  BoardModel b = c.board;
  b.markers[2].id = 587;
  EXPECT_EQ(test::error_of([&] { static_cast<void>(make_detector(b, c.camera)); }),
            "board.markers.C.id = 587: must be an integer in [0, 586]");
  b.markers[2].id = 0;
  EXPECT_EQ(test::error_of([&] { static_cast<void>(make_detector(b, c.camera)); }),
            "board.markers.C.id = 0: board.markers.A.id is the same");
  b.family = AprilTagFamily::tagStandard41h12;
  b.markers[2].id = 2114;
  EXPECT_NE(make_detector(b, c.camera), nullptr);
}

// The axes scenario (the board moved along x and y at 0.8 m, tags of 28 px, 3.5 px per
// cell), every third frame, tracking: every tag is found in every frame, near its truth.
TEST(AprilTagDetector, FindsEveryTagOfAMovingBoard) {
  const Config c = apriltag_config();
  const test::MovingBoardRun run = test::run_moving_tag_board(c);
  EXPECT_LT(run.worst_px, 0.3);
  EXPECT_GT(run.tracked, 40);  // of 50: the window holds the board from frame to frame
}

}  // namespace
}  // namespace markerservo
