#include <gtest/gtest.h>

#include "markerservo/eval/closed_loop.hpp"

namespace markerservo {
namespace {

class ClosedLoop : public ::testing::TestWithParam<const char*> {};

// Seeded random starts within 10 cm and 25 degrees converge to under 0.1 px.
TEST_P(ClosedLoop, ConvergesFromRandomStarts) {
  Config config = default_config();
  config.servo.law = GetParam();
  ClosedLoopOptions o;
  o.trials = 60;
  const ClosedLoopResult r = run_closed_loop(config, o);
  ASSERT_EQ(r.trials.size(), 60u);
  EXPECT_EQ(r.converged, 60) << GetParam();
  EXPECT_LT(r.max_final_error_px, 0.1);
  for (const ClosedLoopTrial& t : r.trials) {
    EXPECT_LE(t.start_offset_m, 0.1);
    EXPECT_LE(t.start_angle_deg, 25.0);
  }
  // Starts are not trivial: most begin tens of pixels away.
  EXPECT_GT(r.trials[0].start_error_px + r.trials[1].start_error_px, 10.0);
}

INSTANTIATE_TEST_SUITE_P(Laws, ClosedLoop, ::testing::Values("least_squares", "pose", "triangles"));

TEST(ClosedLoopOptions, BadOptionsAreAnError) {
  ClosedLoopOptions o;
  o.gain = 0;
  EXPECT_THROW((void)run_closed_loop(default_config(), o), std::exception);
}

}  // namespace
}  // namespace markerservo
