// Issue 12's measurement: synthetic footage through the controller, the control loop and
// the MELFA sink to a stand-in controller that answers every 3.5 ms, every 7.11 ms or at
// once, with the default config (cycle_ms 7.11): the commanded tool, measured from the
// controller's side, never moves faster than limits.linear_speed over any 100 ms window.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <string>
#include <thread>
#include <tuple>

#include "markerservo/kinematics/arm_kinematics.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/sinks/melfa_sink.hpp"
#include "markerservo/synth/lighting.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/scenario.hpp"
#include "melfa_test_util.hpp"

namespace markerservo {
namespace {

constexpr double kFps = 30.0;
// The axes scenario's fastest stretch (frames 210 to 299, up to about 0.235 m/s).
constexpr int kFirst = 210, kLast = 299;

/// The default config, or with the linear gain doubled: then the footage asks for up to
/// 0.47 m/s and the limit binds.
Config test_config(bool saturated) {
  Config c = default_config();
  if (saturated) c.servo.gain_linear *= 2;
  return c;
}

using Twists = std::vector<std::optional<Vector6d>>;

/// The robot-axis twist of each frame of the stretch (nullopt: not seen), from rendered
/// frames through the fast detector and the configured law, with the default gains [0] and
/// with the linear gain doubled [1]; armed on frame 0. Each frame is rendered once, for both.
std::array<Twists, 2> render_twists() {
  const Config config = test_config(false);
  const Scenario scenario("axes", 1);
  // Four rays a pixel instead of sixteen: the footage only has to move the board.
  RenderOptions options;
  options.supersample = 2;
  const SceneRenderer renderer(config.camera, config.board, lighting_preset("afternoon"), options,
                               1);
  std::array<ServoController, 2> controllers{ServoController(test_config(false)),
                                             ServoController(test_config(true))};
  const cv::Mat first = renderer.render({scenario.at(0.0)}, 0);
  for (ServoController& c : controllers) {
    c.update(first);
    EXPECT_TRUE(c.arm());
  }
  std::array<Twists, 2> twists;
  for (int i = kFirst; i <= kLast; ++i) {
    const cv::Mat frame = renderer.render({scenario.at(i / kFps)}, i);
    for (std::size_t k = 0; k < 2; ++k) {
      const ServoOutput o = controllers[k].update(frame);
      twists[k].push_back(o.valid() ? std::optional<Vector6d>(controllers[k].to_robot(o.twist))
                                    : std::nullopt);
    }
  }
  return twists;
}

// Each case is a process of its own under ctest: the fixture melfa_twists (the test
// MelfaSpeedFootage.*) renders the stretch once and leaves the twists in this file, stamped
// with this program's build, so that a file of another build is never read.
const std::filesystem::path kTwistFile = MARKERSERVO_MELFA_TWISTS;

std::string build_stamp() {
  std::error_code ec;
  const auto t = std::filesystem::last_write_time("/proc/self/exe", ec);
  return ec ? std::string("unknown") : std::to_string(t.time_since_epoch().count());
}

void write_twists(const std::array<Twists, 2>& twists) {
  const std::filesystem::path tmp = kTwistFile.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << build_stamp() << "\n" << std::setprecision(17);
    for (int saturated = 0; saturated < 2; ++saturated) {
      for (const auto& t : twists[static_cast<std::size_t>(saturated)]) {
        out << saturated << ' ' << (t ? 1 : 0);
        for (int k = 0; k < 6; ++k) out << ' ' << (t ? (*t)[k] : 0.0);
        out << "\n";
      }
    }
  }
  std::filesystem::rename(tmp, kTwistFile);
}

/// The file's twists, or nullopt when it is missing, of another build or incomplete.
std::optional<std::array<Twists, 2>> read_twists() {
  std::ifstream in(kTwistFile);
  std::string stamp;
  if (!std::getline(in, stamp) || stamp != build_stamp()) return std::nullopt;
  std::array<Twists, 2> twists;
  int saturated = 0, valid = 0;
  while (in >> saturated >> valid) {
    Vector6d t;
    for (int k = 0; k < 6; ++k) in >> t[k];
    if (!in || saturated < 0 || saturated > 1) return std::nullopt;
    twists[static_cast<std::size_t>(saturated)].push_back(valid != 0 ? std::optional(t)
                                                                     : std::nullopt);
  }
  const auto frames = static_cast<std::size_t>(kLast - kFirst + 1);
  if (twists[0].size() != frames || twists[1].size() != frames) return std::nullopt;
  return twists;
}

const Twists& footage_twists(bool saturated) {
  static const std::array<Twists, 2> cache = [] {
    if (std::optional<std::array<Twists, 2>> t = read_twists()) return *t;
    return render_twists();
  }();
  return cache[saturated ? 1 : 0];
}

TEST(MelfaSpeedFootage, TheStretchIsRenderedOnceForEveryCase) {
  const std::array<Twists, 2> twists = render_twists();
  ASSERT_NO_THROW(write_twists(twists));
  // What the cases will read is what was rendered.
  const std::optional<std::array<Twists, 2>> back = read_twists();
  ASSERT_TRUE(back.has_value());
  for (std::size_t s = 0; s < 2; ++s) {
    for (std::size_t i = 0; i < twists[s].size(); ++i) {
      ASSERT_EQ((*back)[s][i].has_value(), twists[s][i].has_value()) << i;
      if (twists[s][i]) {
        EXPECT_EQ(*(*back)[s][i], *twists[s][i]) << i;
      }
    }
  }
}

mxt::Pose home_pose_mxt() {
  const Eigen::Isometry3d T = ArmKinematics::rv6s().T_base_tool(SimArm::rv6s_home());
  return mxt::to_mxt_pose(T, Eigen::Vector3d::Zero());
}

/// The stand-in's cycle [ms] (0 answers at once) and whether the footage saturates the limit.
using SpeedCase = std::tuple<double, bool>;
class MelfaSpeed : public ::testing::TestWithParam<SpeedCase> {};

TEST_P(MelfaSpeed, CommandedToolNeverExceedsTheLimitOverAny100msWindow) {
  const auto [cycle_ms, saturated] = GetParam();
  const auto& twists = footage_twists(saturated);
  double wanted = 0;
  for (const auto& t : twists) wanted = std::max(wanted, t ? t->head<3>().norm() : 0.0);
  ASSERT_GT(wanted, saturated ? 0.4 : 0.15);  // the stretch moves: a window can show a runaway

  const Config config = test_config(saturated);
  test::StandInController controller(cycle_ms, home_pose_mxt());
  MelfaSinkSettings melfa = config.sinks.melfa;  // cycle_ms 7.11, whatever the stand-in does
  melfa.port = controller.port();
  MelfaSink sink(melfa, config.limits);
  ASSERT_TRUE(test::wait_for([&] { return sink.status().state == MelfaLinkState::streaming; }));
  {
    ControlLoop loop(config.limits, {std::ref<Sink>(sink)}, config.robot.rate_hz);
    loop.set_enabled(true);
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < twists.size(); ++i) {
      loop.submit(twists[i], loop.now_s());
      std::this_thread::sleep_until(
          start + std::chrono::duration<double>(static_cast<double>(i + 1) / kFps));
    }
    loop.stop();
  }
  const std::vector<test::ReceivedMove> moves = controller.moves();
  ASSERT_GT(moves.size(), 100u);
  const double peak = test::peak_speed(moves, 0.1);
  const MelfaStatus s = sink.status();
  std::printf(
      "stand-in cycle %s: %zu MOVEs, peak %.1f mm/s over 100 ms (wanted up to %.1f), "
      "measured cycle %.2f ms%s\n",
      cycle_ms > 0 ? std::to_string(cycle_ms).c_str() : "immediate", moves.size(), 1000 * peak,
      1000 * wanted, s.measured_cycle_ms, s.cycle_mismatch ? " (mismatch reported)" : "");
  RecordProperty("peak_mm_s", std::to_string(1000 * peak));
  // With the default config the footage stays below the limit: the figure must too. At the
  // limit, the kernel's receive stamps of loopback can come after the sink's send returned
  // (softirq deferred on a busy machine): 1 % for that.
  EXPECT_LE(peak, config.limits.linear_speed * (saturated ? 1.01 : 1.0));
  // It followed the footage: not held still by some fault.
  EXPECT_GT(peak, 0.6 * std::min(wanted, config.limits.linear_speed));
  // The sink measures the cycle the stand-in kept (the median of its last 64 replies, as the
  // sink's): its nominal cycle on an idle machine, longer on a loaded one, where the stand-in's
  // thread misses ticks (a 3.5 ms stand-in kept 8 ms under a load of 7).
  const double kept_ms = controller.kept_cycle_ms(64);
  const double kept_all_ms = controller.kept_cycle_ms();
  EXPECT_NEAR(s.measured_cycle_ms, kept_ms, 0.25 * std::max(kept_ms, 1.0));
  // A mismatch with cycle_ms (7.11) is reported when the kept cycle is 20 % off it; judged
  // here only away from that edge.
  const double off = std::abs(kept_all_ms - 7.11) / 7.11;
  if (off > 0.3) {
    EXPECT_TRUE(s.cycle_mismatch) << kept_all_ms;
  }
  if (off < 0.1 && std::abs(kept_ms - 7.11) / 7.11 < 0.1) {
    EXPECT_FALSE(s.cycle_mismatch) << kept_ms;
  }
  if (s.cycle_mismatch) {
    EXPECT_NE(s.cycle_message.find("sinks.melfa.cycle_ms is 7.11 ms"), std::string::npos)
        << s.cycle_message;
  }
  std::printf("stand-in kept %.2f ms (last 64 replies), %.2f ms (all)\n", kept_ms, kept_all_ms);
}

std::string case_name(const ::testing::TestParamInfo<SpeedCase>& p) {
  const auto [cycle_ms, saturated] = p.param;
  return std::string(cycle_ms == 3.5    ? "Every3_5ms"
                     : cycle_ms == 7.11 ? "Every7_11ms"
                                        : "Immediately") +
         (saturated ? "AtTheLimit" : "");
}

INSTANTIATE_TEST_SUITE_P(StandIn, MelfaSpeed,
                         ::testing::Combine(::testing::Values(3.5, 7.11, 0.0), ::testing::Bool()),
                         case_name);

}  // namespace
}  // namespace markerservo
