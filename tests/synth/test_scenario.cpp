#include <gtest/gtest.h>

#include <numbers>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/scenario.hpp"
#include "markerservo/synth/truth.hpp"
#include "support/units.hpp"

namespace markerservo {
namespace {

using test::kDeg;

Vector6d displacement_at(const Scenario& s, double t) {
  return board_displacement(s.at(0.0).T_camera_board, s.at(t).T_camera_board);
}

TEST(Scenario, AxesMovesEachAxisOutAndBackAlone) {
  const Scenario s("axes", 3);
  EXPECT_NEAR(displacement_at(s, 0.0).norm(), 0.0, 1e-15);
  // Segment i (1 s of stillness, then 3 s per axis) peaks at a quarter of its length.
  const Vector6d amplitude{0.12, 0.08, 0.25, 25 * kDeg, 25 * kDeg, 40 * kDeg};
  for (int i = 0; i < 6; ++i) {
    const double start = 1.0 + 3.0 * i;
    for (const double sign : {1.0, -1.0}) {
      const double t = start + (sign > 0 ? 0.75 : 2.25);
      const Vector6d d = displacement_at(s, t);
      for (int j = 0; j < 6; ++j) {
        const double expected = i == j ? sign * amplitude[i] : 0.0;
        // Tremor and sway: a few millimetres, a fraction of a degree.
        const double tolerance = j < 3 ? 0.006 : 1.0 * kDeg;
        EXPECT_NEAR(d[j], expected, tolerance)
            << "axis " << i << " at t = " << t << ", component " << j;
      }
    }
    EXPECT_NEAR(displacement_at(s, start + 3.0).norm(), 0.0, 0.01)
        << "back at the end of axis " << i;
  }
}

// The last frame of a clip is at its very end: the board is where the motion ended, not
// back where the last segment began (a jump that put a ghost of the earlier pose into the
// last frame's exposure, and the truth there).
TEST(Scenario, TheEndIsWhereTheLastSegmentEnds) {
  for (const ScenarioInfo& info : scenario_catalogue()) {
    const Scenario s(info.name, 1);
    const double end = s.duration();
    const Vector6d d =
        board_displacement(s.at(end - 1e-6).T_camera_board, s.at(end).T_camera_board);
    EXPECT_LT(d.head<3>().norm(), 1e-6) << info.name;
    EXPECT_LT(d.tail<3>().norm(), 1e-5) << info.name;
    EXPECT_EQ(s.at(end).phase, s.at(end - 1e-6).phase) << info.name;
    EXPECT_TRUE(s.at(end + 1.0).T_camera_board.isApprox(s.at(end).T_camera_board, 1e-12))
        << info.name;
  }
}

TEST(Scenario, StillHasOnlyTremor) {
  const Scenario s("still", 1);
  for (double t = 0; t < 10; t += 0.1) {
    const Vector6d d = displacement_at(s, t);
    EXPECT_LT(d.head<3>().norm(), 0.006);
    EXPECT_LT(d.tail<3>().norm(), 1.0 * kDeg);
  }
  // ... but the hand is never perfectly still.
  EXPECT_GT(displacement_at(s, 1.3).head<3>().norm(), 1e-5);
}

TEST(Scenario, TremorDependsOnTheSeedOnly) {
  const Scenario a("combined", 1), b("combined", 1), c("combined", 2);
  EXPECT_TRUE(a.at(5.0).T_camera_board.isApprox(b.at(5.0).T_camera_board, 0.0));
  EXPECT_FALSE(a.at(5.0).T_camera_board.isApprox(c.at(5.0).T_camera_board, 1e-9));
}

TEST(Scenario, UnknownNameListsTheKnownOnes) {
  try {
    Scenario("spin", 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "\"spin\": unknown scenario; known are axes, combined, shake, far, "
                 "tilt, edge, occluded, still, ramp, tour, violent-shake, light, steep");
  }
}

// `light`: the preset's light for 2 s, then 6500 K to 3000 K over 10 s, exposure steps of
// one stop (+1, 0, -1, 0, 2 s each), the lamp on 1 s into its phase with the exposure a stop
// down a second later, and back to 6500 K with the lamp on; the board moves gently all along.
TEST(Scenario, LightChangesWithinTheRun) {
  const Scenario s("light", 1);
  EXPECT_NEAR(s.duration(), 34.0, 1e-9);
  EXPECT_EQ(s.at(1.0).light, LightChange{});
  EXPECT_EQ(s.at(1.0).phase, "steady");
  EXPECT_EQ(s.at(7.0).phase, "warm");
  EXPECT_NEAR(s.at(7.0).light.temperature_k, 4750, 1e-6);
  EXPECT_NEAR(s.at(12.5).light.temperature_k, 3000, 1e-9);
  EXPECT_EQ(s.at(12.5).light.exposure_stops, 1.0);
  EXPECT_EQ(s.at(14.5).light.exposure_stops, 0.0);
  EXPECT_EQ(s.at(16.5).light.exposure_stops, -1.0);
  EXPECT_EQ(s.at(18.5).light.exposure_stops, 0.0);
  EXPECT_EQ(s.at(20.5).phase, "lamp");
  EXPECT_EQ(s.at(20.5).light.lamp, 0.0);
  EXPECT_EQ(s.at(21.5).light.lamp, 1.0);
  EXPECT_EQ(s.at(21.5).light.exposure_stops, 0.0);
  EXPECT_EQ(s.at(22.5).light.exposure_stops, -1.0);
  EXPECT_EQ(s.at(30.0).phase, "back");
  EXPECT_NEAR(s.at(34.0).light.temperature_k, 6500, 1e-9);
  // Gently: within 5 cm, 8 cm in depth and 15 degrees.
  for (double t = 0; t < s.duration(); t += 0.25) {
    const Vector6d d = displacement_at(s, t);
    EXPECT_LT(d.head<2>().cwiseAbs().maxCoeff(), 0.056) << t;
    EXPECT_LT(std::abs(d[2]), 0.086) << t;
    EXPECT_LT(d.tail<3>().cwiseAbs().maxCoeff(), 16 * kDeg) << t;
  }
  // Every other scenario keeps the preset's light.
  EXPECT_EQ(Scenario("tour", 1).at(50.0).light, LightChange{});
}

FrameTruth truth_at(const Scenario& s, double t) {
  const Config c = default_config();
  return compute_truth(c.camera, c.board, s.at(t), s.at(0).T_camera_board, 0, t, 0);
}

TEST(Scenario, OccludedHidesMarkerDThenC) {
  const Scenario s("occluded", 1);
  const FrameTruth d = truth_at(s, 1.0 + 2.0);  // cover-D at its peak
  EXPECT_LT(d.markers[3].visibility, 0.2);
  EXPECT_DOUBLE_EQ(d.markers[0].visibility, 1.0);
  EXPECT_DOUBLE_EQ(d.markers[2].visibility, 1.0);
  const FrameTruth c = truth_at(s, 5.0 + 2.0);  // cover-C at its peak
  EXPECT_LT(c.markers[2].visibility, 0.2);
  EXPECT_DOUBLE_EQ(c.markers[3].visibility, 1.0);
  EXPECT_DOUBLE_EQ(truth_at(s, 0.5).markers[3].visibility, 1.0);
}

TEST(Scenario, EdgePushesMarkersOutOfTheFrame) {
  const Scenario s("edge", 1);
  const FrameTruth left = truth_at(s, 1.0 + 1.5);
  EXPECT_DOUBLE_EQ(left.markers[0].visibility, 0.0);  // A
  EXPECT_DOUBLE_EQ(left.markers[3].visibility, 0.0);  // D
  EXPECT_DOUBLE_EQ(left.markers[1].visibility, 1.0);
  EXPECT_DOUBLE_EQ(left.markers[2].visibility, 1.0);
  const FrameTruth top = truth_at(s, 7.0 + 1.5);
  EXPECT_DOUBLE_EQ(top.markers[0].visibility, 0.0);
  EXPECT_DOUBLE_EQ(top.markers[1].visibility, 0.0);
}

TEST(Scenario, FarReachesTwoAndAHalfMetres) {
  const Scenario s("far", 1);
  EXPECT_NEAR(s.at(7.5).T_camera_board.translation().z(), 2.5, 0.2);
}

TEST(Shutter, FastMotionGetsSeveralInstantsStillGetsOne) {
  const Config c = default_config();
  double blur = 0;
  const Scenario shake("shake", 1);
  const auto fast = shutter_states(shake, c.camera, c.board, 2.0, 1.0 / 40, blur);
  EXPECT_GT(blur, 5.0);
  EXPECT_GE(fast.size(), 8u);
  const Scenario still("still", 1);
  EXPECT_EQ(shutter_states(still, c.camera, c.board, 2.0, 1.0 / 40, blur).size(), 1u);
  EXPECT_LT(blur, 0.25);
}

}  // namespace
}  // namespace markerservo
