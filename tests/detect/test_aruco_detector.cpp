#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"
#include "support/tag_scenes.hpp"

namespace markerservo {
namespace {

Config aruco_config() {
  return load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/aruco-board.yaml");
}

using test::kTagTurns;
using test::tag_pose;
using test::tag_renderer;

TEST(ArucoDetector, FindsEachTagAtItsProjectedCentre) {
  const Config c = aruco_config();
  const SceneRenderer r = tag_renderer(c, c.board);
  auto detector = make_detector(c.board, c.camera, {"fast", false});
  for (const Eigen::Vector3d& w : kTagTurns) {
    const SceneState s = tag_pose(w);
    const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
    const Detection d = detector->detect(r.render({s}, 0));
    EXPECT_FALSE(d.tracked);
    for (std::size_t k = 0; k < 4; ++k) {
      ASSERT_EQ(d.markers[k].status, MarkerStatus::found)
          << kMarkerNames[k] << " at " << w.transpose();
      EXPECT_LT((d.markers[k].uv - truth.markers[k].uv).norm(), 0.1)
          << kMarkerNames[k] << " at " << w.transpose();
      // The tag's side as the depth estimates take it: about f * outer_size / z.
      const double z = (s.T_camera_board * c.board.marker_points()[k]).z();
      EXPECT_NEAR(d.markers[k].size_px, c.camera.fx * c.board.outer_size / z,
                  0.35 * c.camera.fx * c.board.outer_size / z)
          << kMarkerNames[k] << " at " << w.transpose();
    }
  }
}

TEST(ArucoDetector, TracksAStillBoardInAWindowAndSearchesTheFrameWithoutTracking) {
  const Config c = aruco_config();
  const SceneRenderer r = tag_renderer(c, c.board);
  const cv::Mat frame = r.render({tag_pose(kTagTurns[1])}, 0);
  auto tracking = make_detector(c.board, c.camera, {"fast", true});
  const Detection first = tracking->detect(frame);
  const Detection second = tracking->detect(frame);
  EXPECT_EQ(first.found(), 4);
  EXPECT_FALSE(first.tracked);
  EXPECT_EQ(second.found(), 4);
  EXPECT_TRUE(second.tracked);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_LT((first.markers[k].uv - second.markers[k].uv).norm(), 1e-3) << kMarkerNames[k];
  }
  auto alone = make_detector(c.board, c.camera, {"fast", false});
  static_cast<void>(alone->detect(frame));
  EXPECT_FALSE(alone->detect(frame).tracked);
  // An unusable frame finds nothing and forgets the board.
  EXPECT_EQ(tracking->detect(cv::Mat()).found(), 0);
  EXPECT_FALSE(tracking->detect(frame).tracked);
}

TEST(ArucoDetector, TagsOfOtherIdsOrAnotherDictionaryAreNotTheBoard) {
  const Config c = aruco_config();
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  BoardModel other_ids = c.board;
  for (std::size_t k = 0; k < 4; ++k) other_ids.markers[k].id = static_cast<int>(k) + 4;
  BoardModel other_dictionary = c.board;
  other_dictionary.dictionary = ArucoDictionary::d5x5_50;
  BoardModel swapped = c.board;
  std::swap(swapped.markers[0].id, swapped.markers[1].id);
  for (const Eigen::Vector3d& w : {kTagTurns[0], kTagTurns[2]}) {
    const SceneState s = tag_pose(w);
    EXPECT_EQ(detector->detect(tag_renderer(c, other_ids).render({s}, 0)).found(), 0);
    EXPECT_EQ(detector->detect(tag_renderer(c, other_dictionary).render({s}, 0)).found(), 0);
    // Tags A and B swapped: each is found where the other one's square is.
    const Detection d = detector->detect(tag_renderer(c, swapped).render({s}, 0));
    const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
    ASSERT_EQ(d.found(), 4);
    EXPECT_LT((d.markers[0].uv - truth.markers[1].uv).norm(), 0.1);
    EXPECT_LT((d.markers[1].uv - truth.markers[0].uv).norm(), 0.1);
  }
}

// A covered tag is predicted from the other three (the homography of their corners), near
// its true place, and never reported found.
TEST(ArucoDetector, ACoveredTagIsPredictedFromTheOtherThree) {
  const Config c = aruco_config();
  const SceneRenderer r = tag_renderer(c, c.board);
  const SceneState s = tag_pose(kTagTurns[1]);
  const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
  auto detector = make_detector(c.board, c.camera, {"fast", true});
  const cv::Mat clear = r.render({s}, 0);
  ASSERT_EQ(detector->detect(clear).found(), 4);
  for (std::size_t covered = 0; covered < 4; ++covered) {
    cv::Mat frame = clear.clone();
    const Eigen::Vector2d at = truth.markers[covered].uv;
    const double half = 0.8 * c.camera.fx * c.board.outer_size / s.T_camera_board.translation().z();
    cv::rectangle(frame, cv::Point2d(at.x() - half, at.y() - half),
                  cv::Point2d(at.x() + half, at.y() + half), cv::Scalar(128, 128, 128), cv::FILLED);
    // Tracked from the clear frame, then searched afresh: the same answer.
    for (int pass = 0; pass < 2; ++pass) {
      const Detection d = detector->detect(frame);
      EXPECT_EQ(d.found(), 3) << kMarkerNames[covered];
      EXPECT_EQ(d.markers[covered].status, MarkerStatus::predicted) << kMarkerNames[covered];
      EXPECT_LT((d.markers[covered].uv - truth.markers[covered].uv).norm(), 0.5)
          << kMarkerNames[covered];
      EXPECT_EQ(d.markers[covered].size_px, 0.0);
      for (std::size_t k = 0; k < 4; ++k) {
        if (k == covered) continue;
        EXPECT_LT((d.markers[k].uv - truth.markers[k].uv).norm(), 0.1) << kMarkerNames[k];
      }
    }
    ASSERT_EQ(detector->detect(clear).found(), 4);
  }
}

TEST(ArucoDetector, ABoardBuiltInCodeWithABadIdIsAnError) {
  const Config c = aruco_config();
  BoardModel b = c.board;
  b.markers[2].id = 50;
  EXPECT_THROW(static_cast<void>(make_detector(b, c.camera)), Error);
  b.markers[2].id = 0;
  EXPECT_THROW(static_cast<void>(make_detector(b, c.camera)), Error);
  EXPECT_THROW(static_cast<void>(make_detector(c.board, c.camera, {"slow"})), Error);
}

// The axes scenario (the board moved along x and y at 0.8 m, tags of 28 px, 4.7 px per
// cell), every third frame: every tag is found in every frame, near its truth.
TEST(ArucoDetector, FindsEveryTagOfAMovingBoard) {
  const Config c = aruco_config();
  const test::MovingBoardRun run = test::run_moving_tag_board(c);
  EXPECT_LT(run.worst_px, 0.3);
}

}  // namespace
}  // namespace markerservo
