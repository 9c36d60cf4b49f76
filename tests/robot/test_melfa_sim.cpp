// The MELFA controller simulator, driven packet by packet from a raw UDP socket.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>

#include "../cli/run_cli.hpp"
#include "../sinks/melfa_test_util.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/robot/melfa_sim.hpp"
#include "support/temp_dir.hpp"
#include "support/units.hpp"

namespace markerservo {
namespace {

using test::RawPeer;
using test::wait_for;

using test::kDeg;

MelfaSimOptions options() {
  MelfaSimOptions o;
  o.port = 0;
  return o;
}

mxt::Packet null_packet(std::uint32_t ccount) {
  mxt::Packet p;
  p.recv_type = mxt::DataType::fb_pose;
  p.extra[0].type = mxt::DataType::fb_joint;
  p.extra[0].dat = mxt::Joint{};
  p.extra[1].type = mxt::DataType::fjoint;
  p.extra[1].dat = mxt::Joint{};
  p.extra[2].type = mxt::DataType::fb_pulse;  // not simulated: answered as none
  p.extra[2].dat = mxt::Pulse{};
  p.ccount = ccount;  // dat stays empty: SendType none
  return p;
}

mxt::Packet joint_move(std::uint32_t ccount, const Vector6d& q) {
  mxt::Packet p = null_packet(ccount);
  p.command = mxt::Command::move;
  p.send_type = mxt::DataType::joint;
  mxt::Joint j;
  for (std::size_t i = 0; i < 6; ++i) j.j[i] = static_cast<float>(q[static_cast<Eigen::Index>(i)]);
  p.dat = j;
  return p;
}

/// Sends p and returns the decoded reply (nullopt on timeout or garbage).
std::optional<mxt::Packet> exchange(RawPeer& peer, int port, const mxt::Packet& p,
                                    double timeout_s = 2.0) {
  peer.send_to(port, mxt::encode(p, mxt::Direction::to_controller));
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    const auto bytes = peer.receive(timeout_s);
    if (!bytes) return std::nullopt;
    const mxt::Decoded d = mxt::decode(*bytes, mxt::Direction::to_pc);
    if (d.status == mxt::DecodeStatus::ok && d.packet->ccount == p.ccount) return d.packet;
  }
  return std::nullopt;
}

// The controller program opens one PC address: a second sender is neither answered nor
// obeyed, until restart().
TEST(MelfaSim, ServesOnlyItsFirstPeer) {
  MelfaSimOptions o = options();
  o.error_after_missed = 100000;  // the pauses of this test are no timeout
  MelfaSim sim(o);
  RawPeer pc, other;
  ASSERT_TRUE(exchange(pc, sim.port(), null_packet(1)).has_value());
  const Vector6d q = sim.q();
  Vector6d turned = q;
  turned[0] += 1 * kDeg;
  EXPECT_FALSE(exchange(other, sim.port(), joint_move(2, turned), 0.3).has_value());
  EXPECT_GE(sim.stats().foreign, 1u);
  EXPECT_EQ(sim.stats().moves, 0u);
  ASSERT_FALSE(sim.warnings().empty());
  EXPECT_NE(sim.warnings().back().find("serving only"), std::string::npos);
  ASSERT_TRUE(exchange(pc, sim.port(), null_packet(3)).has_value());  // the first still is
  sim.restart();
  EXPECT_TRUE(exchange(other, sim.port(), null_packet(4)).has_value());
}

// reply_immediately answers every packet at once, many per cycle, and logs each MOVE target
// with its receive time.
TEST(MelfaSim, RepliesImmediatelyWhenAsked) {
  MelfaSimOptions o = options();
  o.cycle_ms = 50;
  o.reply_immediately = true;
  MelfaSim sim(o);
  RawPeer pc;
  Vector6d q = sim.q();
  const auto begin = std::chrono::steady_clock::now();
  for (std::uint32_t n = 1; n <= 20; ++n) {
    q[0] += 0.05 * kDeg;
    ASSERT_TRUE(exchange(pc, sim.port(), joint_move(n, q)).has_value()) << n;
  }
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_LT(took_s, 0.5);  // at the cycle's end it would take 20 cycles, 1 s
  EXPECT_EQ(sim.stats().moves, 20u);
  const std::vector<MelfaSimMove> moves = sim.moves();
  ASSERT_EQ(moves.size(), 20u);
  for (std::size_t i = 1; i < moves.size(); ++i) EXPECT_GE(moves[i].time_s, moves[i - 1].time_s);
  EXPECT_EQ(sim.error(), MelfaSimError::none);
}

TEST(MelfaSim, PeakSpeedIsTheFastestWindowOfTargets) {
  std::vector<MelfaSimMove> m;
  // 0.1 m/s for 1 s, then 0.3 m/s for 0.2 s, sampled every 5 ms.
  double x = 0;
  for (int k = 0; k <= 240; ++k) {
    m.push_back({k * 0.005, Eigen::Vector3d(x, 0, 0)});
    x += (k < 200 ? 0.1 : 0.3) * 0.005;
  }
  EXPECT_NEAR(peak_speed(m, 0.1), 0.3, 1e-9);
  EXPECT_NEAR(peak_speed(std::vector<MelfaSimMove>(m.begin(), m.begin() + 150), 0.1), 0.1, 1e-9);
  EXPECT_EQ(peak_speed(std::vector<MelfaSimMove>(m.begin(), m.begin() + 10), 0.1), 0.0);
}

TEST(MelfaSim, AnswersTheRequestedFeedbackAndCCount) {
  MelfaSim sim(options());
  RawPeer peer;
  const auto r = exchange(peer, sim.port(), null_packet(41));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->ccount, 41u);
  EXPECT_EQ(r->recv_type, mxt::DataType::fb_pose);
  EXPECT_EQ(r->extra[0].type, mxt::DataType::fb_joint);
  EXPECT_EQ(r->extra[1].type, mxt::DataType::fjoint);
  EXPECT_EQ(r->extra[2].type, mxt::DataType::none);
  const auto& pose = std::get<mxt::Pose>(r->dat);
  const Eigen::Isometry3d T = sim.tool_pose();
  // The default home: (0.379, 0, 0.393) m, tool straight down.
  EXPECT_NEAR(pose.x, 1000 * T.translation().x(), 1e-3);
  EXPECT_NEAR(pose.x, 379.0, 1.0);
  EXPECT_NEAR(pose.z, 393.0, 1.0);
  EXPECT_TRUE(mxt::from_mxt_pose(pose).linear().isApprox(T.linear(), 1e-5));
  const auto& joints = std::get<mxt::Joint>(r->extra[0].dat);
  EXPECT_NEAR(joints.j[2], 45 * kDeg, 1e-6);
  EXPECT_EQ(sim.state(), MelfaSimState::streaming);
}

TEST(MelfaSim, JointLimitsAndSpeedLimitsHold) {
  MelfaSimOptions o = options();
  o.max_step_deg = 10;  // steps the speed limit must cut
  MelfaSim sim(o);
  RawPeer peer;
  Vector6d q = sim.q();
  std::uint32_t n = 1;
  // J5 (limit 120 deg, home 45) pushed 5 deg per cycle, up to 125 deg.
  for (int i = 0; i < 16; ++i) {
    q[4] += 5 * kDeg;
    ASSERT_TRUE(exchange(peer, sim.port(), joint_move(n++, q)).has_value()) << i;
  }
  for (int i = 0; i < 40; ++i) ASSERT_TRUE(exchange(peer, sim.port(), joint_move(n++, q)));
  EXPECT_NEAR(sim.q()[4], 120 * kDeg, 1e-6);
  EXPECT_GT(sim.stats().limit_hits, 0u);
  EXPECT_GT(sim.stats().speed_limited, 0u);
  const std::vector<MelfaSimSample> path = sim.path();
  const double j5_per_cycle = sim.kinematics().joints()[4].q_dot_max * 0.00711;
  for (std::size_t i = 1; i < path.size(); ++i) {
    ASSERT_TRUE(sim.kinematics().within_limits(path[i].q));
    ASSERT_LE(std::abs(path[i].q[4] - path[i - 1].q[4]), j5_per_cycle + 1e-9) << i;
  }
  EXPECT_EQ(sim.error(), MelfaSimError::none);
}

TEST(MelfaSim, TargetJumpIsAnError) {
  MelfaSim sim(options());
  RawPeer peer;
  ASSERT_TRUE(exchange(peer, sim.port(), null_packet(1)).has_value());
  mxt::Packet p = null_packet(2);
  p.command = mxt::Command::move;
  p.send_type = mxt::DataType::pose;
  mxt::Pose pose = mxt::to_mxt_pose(sim.tool_pose(), Eigen::Vector3d(std::numbers::pi, 0, 0));
  pose.x += 11.0f;  // mm, above max_step_mm = 10
  p.dat = pose;
  EXPECT_FALSE(exchange(peer, sim.port(), p, 0.3).has_value());
  EXPECT_EQ(sim.state(), MelfaSimState::error);
  EXPECT_EQ(sim.error(), MelfaSimError::target_jump);
  EXPECT_LT((sim.target_pose().translation() - sim.tool_pose().translation()).norm(), 1e-6);
}

TEST(MelfaSim, SilenceHoldsThenErrorsUntilRestart) {
  MelfaSimOptions o = options();
  o.error_after_missed = 10;
  MelfaSim sim(o);
  RawPeer peer;
  ASSERT_TRUE(exchange(peer, sim.port(), null_packet(1)).has_value());
  ASSERT_TRUE(wait_for([&] { return sim.state() == MelfaSimState::error; }));
  EXPECT_EQ(sim.error(), MelfaSimError::timeout);
  EXPECT_GE(sim.stats().missed, 10u);
  // In the error state packets are ignored: no reply.
  EXPECT_FALSE(exchange(peer, sim.port(), null_packet(2), 0.2).has_value());
  EXPECT_GE(sim.stats().ignored, 1u);
  sim.restart();
  const auto r = exchange(peer, sim.port(), null_packet(3));
  ASSERT_TRUE(r.has_value());
  EXPECT_GE(r->tcount, 10);  // the controller's timeout counter
  EXPECT_EQ(sim.state(), MelfaSimState::streaming);
}

TEST(MelfaSim, EndEndsStreaming) {
  MelfaSim sim(options());
  RawPeer peer;
  ASSERT_TRUE(exchange(peer, sim.port(), null_packet(1)).has_value());
  mxt::Packet end = null_packet(2);
  end.command = mxt::Command::end;
  EXPECT_TRUE(exchange(peer, sim.port(), end).has_value());  // its last reply
  EXPECT_EQ(sim.state(), MelfaSimState::ended);
  EXPECT_FALSE(exchange(peer, sim.port(), null_packet(3), 0.2).has_value());
}

TEST(MelfaSim, GarbageIsCountedWarnedAndIgnored) {
  MelfaSim sim(options());
  RawPeer peer;
  const auto good = mxt::encode(null_packet(1), mxt::Direction::to_controller);
  peer.send_to(sim.port(), std::span(good.data(), 100));  // short
  std::vector<std::uint8_t> longer(good.begin(), good.end());
  longer.resize(300);
  peer.send_to(sim.port(), longer);  // long
  auto bad_code = good;
  bad_code[0] = 9;
  peer.send_to(sim.port(), bad_code);
  mxt::Packet nan_move = null_packet(1);
  nan_move.command = mxt::Command::move;
  nan_move.send_type = mxt::DataType::pose;
  nan_move.dat = mxt::Pose{std::numeric_limits<float>::quiet_NaN(), 0, 0, 0, 0, 0, 0, 0, 0, 0};
  peer.send_to(sim.port(), mxt::encode(nan_move, mxt::Direction::to_controller));
  mxt::Packet pulse_move = null_packet(1);
  pulse_move.command = mxt::Command::move;
  pulse_move.send_type = mxt::DataType::pulse;
  pulse_move.dat = mxt::Pulse{};
  peer.send_to(sim.port(), mxt::encode(pulse_move, mxt::Direction::to_controller));
  ASSERT_TRUE(wait_for([&] { return sim.stats().garbage == 5; }));
  const std::vector<std::string> w = sim.warnings();
  ASSERT_EQ(w.size(), 5u);
  EXPECT_NE(w[0].find("ignored 100 bytes from 127.0.0.1:"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find(": wrong_size"), std::string::npos);
  EXPECT_NE(w[1].find("ignored 300 bytes"), std::string::npos) << w[1];
  EXPECT_NE(w[2].find("bad_command"), std::string::npos);
  EXPECT_NE(w[3].find("non_finite"), std::string::npos);
  EXPECT_NE(w[4].find("SendType 3 is not POSE (1) or JOINT (2)"), std::string::npos) << w[4];
  // Nothing moved, and a valid packet is still answered.
  EXPECT_EQ(sim.stats().moves, 0u);
  EXPECT_TRUE(exchange(peer, sim.port(), null_packet(7)).has_value());
}

TEST(MelfaSim, OptionErrorsNameTheOption) {
  MelfaSimOptions o = options();
  o.cycle_ms = 0;
  try {
    MelfaSim sim(o);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "melfa-sim cycle_ms = 0: must be a number in (0, 100]");
  }
  o = options();
  o.q_home[1] = 3.0;
  EXPECT_THROW(MelfaSim sim(o), Error);
}

TEST(MelfaSim, CommandLineWritesThePathCsvAndPlot) {
  const std::filesystem::path dir = test::test_dir("melfa_sim");
  const auto csv = dir / "path.csv", png = dir / "path.png";
  const test::CliResult r = test::run_cli("melfa-sim --port 0 --seconds 0.3 --csv " + csv.string() +
                                          " --path-png " + png.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("melfa-sim: RV-6S on udp 127.0.0.1:"), std::string::npos) << r.output;
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("time_s,state,target_x_mm,target_y_mm,target_z_mm,x_mm", 0), 0u);
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_GT(rows, 10);  // 0.3 s of 7.11 ms cycles
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  EXPECT_EQ(test::run_cli("melfa-sim --help").code, 0);
  EXPECT_EQ(test::run_cli("melfa-sim --port 70000").code, 2);
}

}  // namespace
}  // namespace markerservo
