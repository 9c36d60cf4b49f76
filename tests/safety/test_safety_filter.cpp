#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/safety_filter.hpp"

namespace markerservo {
namespace {

constexpr double kPeriod = 0.01;
constexpr double kTol = 1e-12;

Vector6d twist(double vx, double vy, double vz, double wx, double wy, double wz) {
  Vector6d t;
  t << vx, vy, vz, wx, wy, wz;
  return t;
}

/// Runs `steps` periods at a constant input submitted fresh before each step.
TwistCommand run_constant(SafetyFilter& f, const Vector6d& t, double& now, int steps) {
  TwistCommand c;
  for (int i = 0; i < steps; ++i) {
    now += kPeriod;
    f.submit(t, now, now);
    c = f.step(now);
  }
  return c;
}

TEST(SafetyFilter, StartsHaltedUntilInputAndDeadMan) {
  SafetyFilter f(LimitsSettings{}, kPeriod);
  TwistCommand c = f.step(0.0);
  EXPECT_FALSE(c.valid);
  EXPECT_EQ(f.halt_reason(), HaltReason::watchdog);
  f.submit(twist(0.1, 0, 0, 0, 0, 0), 0.0, 0.0);
  c = f.step(0.01);
  EXPECT_FALSE(c.valid);
  EXPECT_EQ(f.halt_reason(), HaltReason::disabled);
  EXPECT_EQ(c.twist, Vector6d::Zero());
  f.set_enabled(true);
  c = f.step(0.02);
  EXPECT_TRUE(c.valid);
  EXPECT_EQ(f.halt_reason(), HaltReason::none);
  EXPECT_EQ(c.sequence, 2u);
  EXPECT_DOUBLE_EQ(c.time_s, 0.02);
}

// The window key's lease: motion until the deadline, judged at each step with the step's own
// time, so nobody needs to call in to end it; a renewal extends it, set_enabled(false) and a
// NaN deadline end it at once.
TEST(SafetyFilter, AnEnableLeaseEndsAtItsDeadlineWithoutAnyCall) {
  SafetyFilter f(LimitsSettings{}, kPeriod);
  double now = 0;
  f.set_enabled_until(0.495);
  EXPECT_TRUE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 49).valid);  // now = 0.49
  EXPECT_FALSE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 1).valid);  // now = 0.50
  EXPECT_EQ(f.halt_reason(), HaltReason::disabled);
  f.set_enabled_until(now + 0.3);  // renewed
  EXPECT_TRUE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 29).valid);
  EXPECT_FALSE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 2).valid);
  f.set_enabled_until(now + 10);
  EXPECT_TRUE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 1).valid);
  f.set_enabled(false);
  EXPECT_FALSE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 1).valid);
  f.set_enabled_until(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(run_constant(f, twist(0.1, 0, 0, 0, 0, 0), now, 1).valid);
  EXPECT_EQ(f.halt_reason(), HaltReason::disabled);
}

TEST(SafetyFilter, ReachesATargetWithinLimitsAndKeepsTheDirectionOfAnOverSpeedOne) {
  const LimitsSettings limits;  // 0.25 m/s, 0.5 rad/s, 1 m/s^2, 2 rad/s^2
  SafetyFilter f(limits, kPeriod);
  f.set_enabled(true);
  double now = 0;
  // Within the limits: reached exactly after the ramp (0.1 m/s at 1 m/s^2: 10 periods).
  const Vector6d small = twist(0.06, -0.08, 0, 0, 0.2, 0);
  TwistCommand c = run_constant(f, small, now, 11);
  EXPECT_TRUE(c.valid);
  EXPECT_LT((c.twist - small).norm(), 1e-12);
  // Over the limits: scaled per part to the limit, keeping each part's direction.
  const Vector6d big = twist(3, 4, 0, 0, 0, -7);
  c = run_constant(f, big, now, 200);
  EXPECT_NEAR(c.twist.head<3>().norm(), limits.linear_speed, 1e-12);
  EXPECT_NEAR(c.twist.tail<3>().norm(), limits.angular_speed, 1e-12);
  EXPECT_LT((c.twist.head<3>().normalized() - big.head<3>().normalized()).norm(), 1e-12);
  EXPECT_LT((c.twist.tail<3>().normalized() - big.tail<3>().normalized()).norm(), 1e-12);
}

TEST(SafetyFilter, RampsUpAndDownAtTheAccelerationLimit) {
  LimitsSettings limits;
  SafetyFilter f(limits, kPeriod);
  f.set_enabled(true);
  double now = 0;
  f.submit(Vector6d::Zero(), now, now);
  static_cast<void>(f.step(now));
  TwistCommand c = run_constant(f, twist(1, 0, 0, 0, 0, 0), now, 1);
  EXPECT_NEAR(c.twist[0], limits.linear_accel * kPeriod, 1e-12);
  c = run_constant(f, twist(1, 0, 0, 0, 0, 0), now, 30);
  EXPECT_NEAR(c.twist[0], limits.linear_speed, 1e-12);
  // A valid zero (board back at its armed pose) decelerates within the limit.
  c = run_constant(f, Vector6d::Zero(), now, 1);
  EXPECT_TRUE(c.valid);
  EXPECT_NEAR(c.twist[0], limits.linear_speed - limits.linear_accel * kPeriod, 1e-12);
  // A long gap between steps does not allow a bigger jump than one period's.
  now += 0.05;
  f.submit(twist(-1, 0, 0, 0, 0, 0), now, now);
  const double before = c.twist[0];
  c = f.step(now);
  EXPECT_NEAR(before - c.twist[0], limits.linear_accel * kPeriod, 1e-12);
}

TEST(SafetyFilter, StopsAtOnceOnInvalidNotSeenOrReleasedDeadMan) {
  for (int which = 0; which < 5; ++which) {
    SafetyFilter f(LimitsSettings{}, kPeriod);
    f.set_enabled(true);
    double now = 0;
    TwistCommand c = run_constant(f, twist(0.2, 0, 0, 0, 0.4, 0), now, 50);
    ASSERT_TRUE(c.valid);
    ASSERT_GT(c.twist.norm(), 0.4);
    now += kPeriod;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    HaltReason expected = HaltReason::invalid;
    switch (which) {
      case 0:
        f.submit(twist(0.2, nan, 0, 0, 0, 0), now, now);
        break;
      case 1:
        f.submit(twist(0, 0, 0, -inf, 0, 0), now, now);
        break;
      case 2:
        f.submit(std::nullopt, now, now);
        expected = HaltReason::not_seen;
        break;
      case 3:
        f.submit(twist(0.2, 0, 0, 0, 0.4, 0), now, now);
        f.set_enabled(false);
        expected = HaltReason::disabled;
        break;
      default:
        f.submit(twist(0.2, 0, 0, 0, 0.4, 0), nan, now);
        break;
    }
    c = f.step(now);
    EXPECT_FALSE(c.valid) << which;
    EXPECT_EQ(c.twist, Vector6d::Zero()) << which;
    EXPECT_EQ(f.halt_reason(), expected) << which;
    // Motion comes back from zero, under the acceleration limit.
    f.set_enabled(true);
    c = run_constant(f, twist(0.2, 0, 0, 0, 0.4, 0), now, 1);
    EXPECT_TRUE(c.valid);
    EXPECT_NEAR(c.twist.head<3>().norm(), 1.0 * kPeriod, 1e-12);
    EXPECT_NEAR(c.twist.tail<3>().norm(), 2.0 * kPeriod, 1e-12);
  }
}

TEST(SafetyFilter, WatchdogFiresWithinWatchdogPlusOnePeriodOfInjectedTime) {
  for (const double period : {0.01, 0.004, 0.007, 0.02}) {
    for (const double watchdog_ms : {100.0, 30.0}) {
      LimitsSettings limits;
      limits.watchdog_ms = watchdog_ms;
      SafetyFilter f(limits, period);
      f.set_enabled(true);
      const double t0 = 1.2345;
      f.submit(twist(0.1, 0, 0, 0, 0, 0), t0, t0);
      double fired = -1;
      for (int k = 1; k < 1000 && fired < 0; ++k) {
        const double now = t0 + k * period;
        const TwistCommand c = f.step(now);
        if (!c.valid) {
          EXPECT_EQ(f.halt_reason(), HaltReason::watchdog);
          fired = now;
        }
      }
      const double w = watchdog_ms / 1000;
      EXPECT_GE(fired - t0, w - 1e-9) << period << " " << watchdog_ms;
      EXPECT_LE(fired - t0, w + period + 1e-9) << period << " " << watchdog_ms;
    }
  }
}

TEST(SafetyFilter, WatchdogWatchesTheFrameAgeAsWellAsTheTwist) {
  SafetyFilter f(LimitsSettings{}, kPeriod);
  f.set_enabled(true);
  // A pipeline that keeps re-sending the twist of a frame from 0 s: halted at 0.1 s.
  for (int k = 0; k <= 12; ++k) {
    const double now = k * kPeriod;
    f.submit(twist(0.1, 0, 0, 0, 0, 0), 0.0, now);
    const TwistCommand c = f.step(now + 1e-4);
    EXPECT_EQ(c.valid, now + 1e-4 < 0.1) << now;
  }
  // A frame stamped after its submission (a wrong clock) is invalid: it could otherwise
  // look fresh for ever.
  f.submit(twist(0.1, 0, 0, 0, 0, 0), 5.0, 0.2);
  EXPECT_FALSE(f.step(0.2).valid);
  EXPECT_EQ(f.halt_reason(), HaltReason::invalid);
}

/// Hostile input: spikes, NaN, infinities, huge values, alternating signs, lost frames,
/// stale frames, dead-man toggling, jittery step times.
TEST(SafetyFilter, NeverExceedsItsLimitsAndNeverEmitsNonFiniteOverSeededHostileInput) {
  std::mt19937_64 rng{42};
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 11);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int run = 0; run < 20; ++run) {
    LimitsSettings limits;
    limits.linear_speed = 0.05 + 0.5 * std::abs(u(rng));
    limits.angular_speed = 0.05 + 1.0 * std::abs(u(rng));
    limits.linear_accel = 0.2 + 3 * std::abs(u(rng));
    limits.angular_accel = 0.2 + 5 * std::abs(u(rng));
    const double period = 0.005 + 0.015 * std::abs(u(rng));
    SafetyFilter f(limits, period);
    f.set_enabled(true);
    double now = 0;
    Vector6d previous = Vector6d::Zero();
    double sign = 1;
    int moving = 0;
    for (int k = 0; k < 3000; ++k) {
      const double dt = period * (0.5 + std::abs(u(rng)));
      now += dt;
      Vector6d t;
      for (Eigen::Index i = 0; i < 6; ++i) t[i] = u(rng);
      std::optional<Vector6d> input = t;
      double frame = now - 0.02 * std::abs(u(rng));
      bool expect_valid = true;
      sign = -sign;
      switch (kind(rng)) {
        case 0:
          (*input)[k % 6] = nan;
          expect_valid = false;
          break;
        case 1:
          (*input)[k % 6] = (k % 2 ? inf : -inf);
          expect_valid = false;
          break;
        case 2:
          *input *= 1e300;  // huge but finite
          break;
        case 3:
          *input = Vector6d::Constant(sign * 1e6);  // alternating-sign spikes
          break;
        case 4:
          input = std::nullopt;
          expect_valid = false;
          break;
        case 5:
          frame = now - 0.5;  // stale
          expect_valid = false;
          break;
        case 6:
          f.set_enabled(false);
          expect_valid = false;
          break;
        case 7:
          (*input)[k % 6] = sign * std::numeric_limits<double>::max();
          break;
        default:
          break;
      }
      f.submit(input, frame, now);
      const TwistCommand c = f.step(now);
      f.set_enabled(true);
      ASSERT_TRUE(c.twist.allFinite());
      ASSERT_EQ(c.valid, expect_valid) << k;
      ASSERT_LE(c.twist.head<3>().norm(), limits.linear_speed * (1 + kTol));
      ASSERT_LE(c.twist.tail<3>().norm(), limits.angular_speed * (1 + kTol));
      if (!c.valid) {
        ASSERT_EQ(c.twist, Vector6d::Zero());
      } else {
        // A halt counts as a previous output of zero.
        const double h = std::min(dt, period);
        ASSERT_LE((c.twist.head<3>() - previous.head<3>()).norm(),
                  limits.linear_accel * h * (1 + 1e-9) + kTol);
        ASSERT_LE((c.twist.tail<3>() - previous.tail<3>()).norm(),
                  limits.angular_accel * h * (1 + 1e-9) + kTol);
        ++moving;
      }
      previous = c.twist;
    }
    EXPECT_GT(moving, 1000);
  }
}

TEST(SafetyFilter, LimitNormKeepsDirectionAndSurvivesHugeComponents) {
  const Eigen::Vector3d v(3, 4, 0);
  EXPECT_EQ(limit_norm(v, 10), v);
  EXPECT_LT((limit_norm(v, 1) - Eigen::Vector3d(0.6, 0.8, 0)).norm(), 1e-15);
  const double m = std::numeric_limits<double>::max();
  const Eigen::Vector3d huge = limit_norm(Eigen::Vector3d(m, -m, 0), 1);
  EXPECT_NEAR(huge.norm(), 1, 1e-15);
  EXPECT_NEAR(huge.x(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(limit_norm(Eigen::Vector3d::Zero(), 1), Eigen::Vector3d::Zero());
}

TEST(SafetyFilter, ErrorsNameTheValueAndTheRule) {
  LimitsSettings bad;
  bad.linear_speed = 0;
  try {
    SafetyFilter f(bad, kPeriod);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "limits.linear_speed = 0: must be a finite number > 0");
  }
  try {
    SafetyFilter f(LimitsSettings{}, -1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "period_s = -1: must be a finite number > 0");
  }
  SafetyFilter f(LimitsSettings{}, kPeriod);
  static_cast<void>(f.step(1.0));
  try {
    static_cast<void>(f.step(0.5));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "now_s = 0.5: must be finite and not before the previous step (1)");
  }
}

TEST(SafetyFilter, ReasonsHaveNames) {
  EXPECT_EQ(to_string(HaltReason::watchdog), "watchdog");
  EXPECT_EQ(to_string(HaltReason::not_seen), "not_seen");
  EXPECT_EQ(to_string(HaltReason::none), "none");
}

}  // namespace
}  // namespace markerservo
