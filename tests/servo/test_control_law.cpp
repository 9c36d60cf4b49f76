#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>

#include "board_view.hpp"
#include "markerservo/servo/control_law.hpp"

namespace markerservo {
namespace {

using testing::home_pose;
using testing::perfect_detection;

struct LawCase {
  LawKind law;
  InteractionAt interaction;
};

std::string case_name(const ::testing::TestParamInfo<LawCase>& info) {
  return std::string(enum_name(info.param.law)) + "_" +
         std::string(enum_name(info.param.interaction));
}

class EveryLaw : public ::testing::TestWithParam<LawCase> {
 protected:
  EveryLaw() {
    config_.servo.law = GetParam().law;
    config_.servo.interaction = GetParam().interaction;
    law_ = make_control_law(config_.servo, config_.camera, config_.board);
  }

  LawResult displaced(const Vector6d& d) {
    EXPECT_TRUE(law_->arm(perfect_detection(config_, home_pose())));
    return law_->displacement(perfect_detection(config_, apply_displacement(home_pose(), d)));
  }

  Config config_ = default_config();
  std::unique_ptr<ControlLaw> law_;
};

// Each axis alone, small: 2 mm or 0.005 rad. Rotations are compared as arc length at the
// board's distance, so that every axis has the same scale.
TEST_P(EveryLaw, IsExactOnNoiselessFeaturesForSmallDisplacements) {
  for (int axis = 0; axis < 6; ++axis) {
    Vector6d d = Vector6d::Zero();
    d[axis] = axis < 3 ? 0.002 : 0.005;
    for (double sign : {1.0, -1.0}) {
      const LawResult r = displaced(sign * d);
      ASSERT_EQ(r.status, LawStatus::ok) << "axis " << axis;
      EXPECT_EQ(r.points, 4);
      for (int k = 0; k < 6; ++k) {
        const double scale = k < 3 ? 1.0 : 0.8;
        const double tol = 0.02 * (axis < 3 ? 0.002 : 0.005 * 0.8);
        EXPECT_NEAR(r.displacement[k] * scale, sign * d[k] * scale, tol)
            << "axis " << axis << " component " << k << " sign " << sign;
      }
    }
  }
}

// Board moved right gives +vx, away from the camera +vz, a turn about its own centre a
// rotation with no translation (PRODUCT.md's conventions), at sizes a hand makes.
TEST_P(EveryLaw, HasTheProductsSigns) {
  Vector6d right = Vector6d::Zero();
  right[0] = 0.05;
  LawResult r = displaced(right);
  ASSERT_EQ(r.status, LawStatus::ok);
  EXPECT_GT(r.displacement[0], 0.04);
  EXPECT_LT(r.displacement.tail<5>().cwiseAbs().maxCoeff(), 0.01);

  Vector6d away = Vector6d::Zero();
  away[2] = 0.1;
  r = displaced(away);
  ASSERT_EQ(r.status, LawStatus::ok);
  EXPECT_GT(r.displacement[2], 0.07);
  EXPECT_LT(r.displacement.head<2>().cwiseAbs().maxCoeff(), 0.005);

  for (int axis = 3; axis < 6; ++axis) {
    Vector6d turn = Vector6d::Zero();
    turn[axis] = 0.2;  // 11 degrees
    r = displaced(turn);
    ASSERT_EQ(r.status, LawStatus::ok);
    // L at the current features alone underestimates large tilts (least squares 0.12 for
    // 0.2, the triangles' median 0.06), the others less; the sign holds for all.
    EXPECT_GT(r.displacement[axis], 0.05) << "axis " << axis;
    // Turned about its own centre: the centre has not moved (a law evaluated at the
    // camera origin would report w x c here, 0.16 m for w = 0.2 at 0.8 m).
    EXPECT_LT(r.displacement.head<3>().norm(), 0.02) << "axis " << axis;
  }
}

TEST_P(EveryLaw, GivesNoCommandBelowThreeMarkersOrUnarmed) {
  EXPECT_EQ(law_->displacement(perfect_detection(config_, home_pose())).status,
            LawStatus::not_armed);
  Detection two = perfect_detection(config_, home_pose());
  two.markers[0].status = MarkerStatus::missing;
  EXPECT_FALSE(law_->arm(two));  // arming needs the whole board
  ASSERT_TRUE(law_->arm(perfect_detection(config_, home_pose())));
  two.markers[3].status = MarkerStatus::predicted;  // predicted is not measured
  const LawResult r = law_->displacement(two);
  EXPECT_EQ(r.status, LawStatus::too_few_markers);
  EXPECT_EQ(r.points, 2);
  EXPECT_EQ(r.displacement, Vector6d::Zero());
  law_->disarm();
  EXPECT_FALSE(law_->armed());
}

INSTANTIATE_TEST_SUITE_P(Laws, EveryLaw,
                         ::testing::Values(LawCase{LawKind::triangles, InteractionAt::mean},
                                           LawCase{LawKind::triangles, InteractionAt::desired},
                                           LawCase{LawKind::triangles, InteractionAt::current},
                                           LawCase{LawKind::least_squares, InteractionAt::mean},
                                           LawCase{LawKind::least_squares, InteractionAt::desired},
                                           LawCase{LawKind::least_squares, InteractionAt::current},
                                           LawCase{LawKind::pose, InteractionAt::mean},
                                           LawCase{LawKind::geometric, InteractionAt::mean}),
                         case_name);

// Three markers: the thesis's fallback (three cyclic orders of one triangle) and least
// squares solve the same 6x6 system, and both still see every axis.
TEST(ThreeMarkers, TrianglesAndLeastSquaresAgreeAndStayExact) {
  Config config = default_config();
  config.servo.law = LawKind::triangles;
  auto triangles = make_control_law(config.servo, config.camera, config.board);
  config.servo.law = LawKind::least_squares;
  auto least = make_control_law(config.servo, config.camera, config.board);
  config.servo.law = LawKind::pose;
  auto pose = make_control_law(config.servo, config.camera, config.board);
  for (auto* law : {triangles.get(), least.get(), pose.get()}) {
    ASSERT_TRUE(law->arm(perfect_detection(config, home_pose())));
  }
  Vector6d d;
  d << 0.002, -0.001, 0.003, 0.004, -0.003, 0.002;
  for (int hidden = 0; hidden < 4; ++hidden) {
    Detection det = perfect_detection(config, apply_displacement(home_pose(), d));
    det.markers[hidden].status = MarkerStatus::missing;
    const LawResult a = triangles->displacement(det);
    const LawResult b = least->displacement(det);
    const LawResult c = pose->displacement(det);
    ASSERT_EQ(a.status, LawStatus::ok);
    ASSERT_EQ(b.status, LawStatus::ok);
    ASSERT_EQ(c.status, LawStatus::ok);
    EXPECT_EQ(a.points, 3);
    EXPECT_LT((a.displacement - b.displacement).norm(), 1e-9) << "hidden " << hidden;
    EXPECT_LT((b.displacement - d).norm(), 2e-4) << "hidden " << hidden;
    EXPECT_LT((c.displacement - d).norm(), 1e-6) << "hidden " << hidden;
  }
}

// The pose law is exact at any size, not only for small displacements.
TEST(PoseLaw, IsExactForLargeDisplacements) {
  Config config = default_config();
  config.servo.law = LawKind::pose;
  auto law = make_control_law(config.servo, config.camera, config.board);
  ASSERT_TRUE(law->arm(perfect_detection(config, home_pose())));
  Vector6d d;
  d << 0.08, -0.05, 0.2, 0.3, -0.35, 0.6;
  const LawResult r =
      law->displacement(perfect_detection(config, apply_displacement(home_pose(), d)));
  ASSERT_EQ(r.status, LawStatus::ok);
  EXPECT_LT((r.displacement - d).norm(), 1e-6);
}

TEST(LawNames, StatusNames) {
  EXPECT_STREQ(status_name(LawStatus::too_few_markers), "too_few_markers");
}

}  // namespace
}  // namespace markerservo

namespace markerservo {
namespace {

// Hostile detections (NaN, infinity, huge and negative values, duplicates, random statuses)
// through every law: never an exception, never a non-finite displacement, no command below
// three finite measured markers.
TEST(HostileDetections, NeverThrowNorGiveNonFiniteCommands) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double specials[] = {nan, inf, -inf, 1e300, -1e300, 0.0, -5.0, 1e-300};
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> unit(0, 1);
  Config config = default_config();
  for (const auto& [law, name] : enum_names(LawKind{})) {
    config.servo.law = law;
    auto l = make_control_law(config.servo, config.camera, config.board);
    ASSERT_TRUE(l->arm(testing::perfect_detection(config, testing::home_pose())));
    for (int trial = 0; trial < 3000; ++trial) {
      Detection d = testing::perfect_detection(config, testing::home_pose());
      int finite_found = 0;
      for (MarkerObservation& m : d.markers) {
        const double r = unit(rng);
        if (r < 0.15) m.status = MarkerStatus::missing;
        if (r > 0.9) m.status = MarkerStatus::predicted;
        if (unit(rng) < 0.3) m.uv.x() = specials[rng() % 8];
        if (unit(rng) < 0.3) m.uv.y() = specials[rng() % 8];
        if (unit(rng) < 0.3) m.size_px = specials[rng() % 8];
        if (unit(rng) < 0.2) m.uv += Eigen::Vector2d(unit(rng) * 40 - 20, unit(rng) * 40 - 20);
        if (unit(rng) < 0.05) m.uv = d.markers[0].uv;  // two markers at one place
        finite_found += m.status == MarkerStatus::found && m.uv.allFinite() ? 1 : 0;
      }
      LawResult r;
      ASSERT_NO_THROW(r = l->displacement(d)) << name << " trial " << trial;
      EXPECT_TRUE(r.displacement.allFinite()) << name << " trial " << trial;
      if (finite_found < 3) {
        EXPECT_NE(r.status, LawStatus::ok) << name << " trial " << trial;
      }
      if (r.status != LawStatus::ok) {
        EXPECT_EQ(r.displacement, Vector6d::Zero());
      }
    }
  }
}

}  // namespace
}  // namespace markerservo
