#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/sinks/melfa_packet.hpp"

namespace markerservo::mxt {
namespace {

std::uint16_t u16_at(const std::array<std::uint8_t, kPacketSize>& b, std::size_t off) {
  return static_cast<std::uint16_t>(b[off] | (b[off + 1] << 8));
}

std::uint32_t u32_at(const std::array<std::uint8_t, kPacketSize>& b, std::size_t off) {
  return static_cast<std::uint32_t>(b[off]) | (static_cast<std::uint32_t>(b[off + 1]) << 8) |
         (static_cast<std::uint32_t>(b[off + 2]) << 16) |
         (static_cast<std::uint32_t>(b[off + 3]) << 24);
}

float f32_at(const std::array<std::uint8_t, kPacketSize>& b, std::size_t off) {
  return std::bit_cast<float>(u32_at(b, off));
}

/// A reply with every field set to a value of its own.
Packet distinct_reply() {
  Packet p;
  p.command = Command::move;
  p.send_type = DataType::pose;
  p.recv_type = DataType::fb_pose;
  p.reserve = 0x0a0b;
  p.dat = Pose{1.5f, -2.25f, 3.125f, 0.5f, -0.25f, 1.0f, 7.0f, 8.0f, 0x01020304u, 0x05060708u};
  p.send_io_type = IoType::out;
  p.recv_io_type = IoType::in;
  p.bit_top = 0x1111;
  p.bit_mask = 0x2222;
  p.io_data = 0x3333;
  p.tcount = 0x4455;
  p.ccount = 0x12345678u;
  Joint j;
  for (std::size_t i = 0; i < 8; ++i) j.j[i] = 0.1f * static_cast<float>(i + 1);
  p.extra[0] = {DataType::fb_joint, 0x0c0d, j};
  Pulse q;
  for (std::size_t i = 0; i < 8; ++i) q.p[i] = -1000 * static_cast<std::int32_t>(i + 1);
  p.extra[1] = {DataType::fb_pulse, 0, q};
  p.extra[2] = {DataType::fpose, 0, Pose{10, 20, 30, 0.1f, 0.2f, 0.3f, 0, 0, 6, 0}};
  return p;
}

TEST(MelfaPacket, ByteLayoutIsTheNotes) {
  const auto b = encode(distinct_reply(), Direction::to_pc);
  static_assert(std::tuple_size_v<decltype(b)> == 196);
  EXPECT_EQ(u16_at(b, 0), 1);              // Command MOVE
  EXPECT_EQ(u16_at(b, 2), 1);              // SendType POSE
  EXPECT_EQ(u16_at(b, 4), 7);              // RecvType FB_POSE
  EXPECT_EQ(u16_at(b, 6), 0x0a0b);         // reserve
  EXPECT_FLOAT_EQ(f32_at(b, 8), 1.5f);     // dat.x
  EXPECT_FLOAT_EQ(f32_at(b, 12), -2.25f);  // dat.y
  EXPECT_FLOAT_EQ(f32_at(b, 16), 3.125f);  // dat.z
  EXPECT_FLOAT_EQ(f32_at(b, 20), 0.5f);    // dat.a
  EXPECT_FLOAT_EQ(f32_at(b, 24), -0.25f);  // dat.b
  EXPECT_FLOAT_EQ(f32_at(b, 28), 1.0f);    // dat.c
  EXPECT_FLOAT_EQ(f32_at(b, 32), 7.0f);    // dat.l1
  EXPECT_FLOAT_EQ(f32_at(b, 36), 8.0f);    // dat.l2
  EXPECT_EQ(u32_at(b, 40), 0x01020304u);   // dat.sflg1
  EXPECT_EQ(u32_at(b, 44), 0x05060708u);   // dat.sflg2
  EXPECT_EQ(u16_at(b, 48), 1);             // SendIOType
  EXPECT_EQ(u16_at(b, 50), 2);             // RecvIOType
  EXPECT_EQ(u16_at(b, 52), 0x1111);        // BitTop
  EXPECT_EQ(u16_at(b, 54), 0x2222);        // BitMask
  EXPECT_EQ(u16_at(b, 56), 0x3333);        // IoData
  EXPECT_EQ(u16_at(b, 58), 0x4455);        // TCount
  // CCount little-endian: the low byte first.
  EXPECT_EQ(b[60], 0x78);
  EXPECT_EQ(b[61], 0x56);
  EXPECT_EQ(b[62], 0x34);
  EXPECT_EQ(b[63], 0x12);
  EXPECT_EQ(u16_at(b, 64), 8);                                  // RecvType1 FB_JOINT
  EXPECT_EQ(u16_at(b, 66), 0x0c0d);                             // reserve1
  EXPECT_FLOAT_EQ(f32_at(b, 68), 0.1f);                         // dat1.j1
  EXPECT_FLOAT_EQ(f32_at(b, 96), 0.8f);                         // dat1.j8
  EXPECT_EQ(u16_at(b, 108), 9);                                 // RecvType2 FB_PULSE
  EXPECT_EQ(static_cast<std::int32_t>(u32_at(b, 112)), -1000);  // dat2.p1
  EXPECT_EQ(static_cast<std::int32_t>(u32_at(b, 140)), -8000);  // dat2.p8
  EXPECT_EQ(u16_at(b, 152), 4);                                 // RecvType3 FPOSE
  EXPECT_FLOAT_EQ(f32_at(b, 156), 10.0f);                       // dat3.x
  EXPECT_EQ(u32_at(b, 188), 6u);                                // dat3.sflg1
  EXPECT_EQ(u32_at(b, 192), 0u);                                // dat3.sflg2, the last 4 bytes
}

TEST(MelfaPacket, CommandDatFollowsSendTypeAndReplyDatRecvType) {
  Packet cmd;
  cmd.command = Command::move;
  cmd.send_type = DataType::joint;
  cmd.recv_type = DataType::fb_pose;
  Joint j;
  j.j[0] = 0.25f;
  cmd.dat = j;
  const auto b = encode(cmd, Direction::to_controller);
  EXPECT_FLOAT_EQ(f32_at(b, 8), 0.25f);
  const Decoded d = decode(b, Direction::to_controller);
  ASSERT_EQ(d.status, DecodeStatus::ok);
  EXPECT_EQ(*d.packet, cmd);
  // The same bytes read as a reply: dat now follows RecvType (FB_POSE), a pose.
  const Decoded r = decode(b, Direction::to_pc);
  ASSERT_EQ(r.status, DecodeStatus::ok);
  EXPECT_TRUE(std::holds_alternative<Pose>(r.packet->dat));
}

TEST(MelfaPacket, RoundTripOfRandomPackets) {
  std::mt19937 rng{42};
  std::uniform_real_distribution<float> value(-1000.0f, 1000.0f);
  std::uniform_int_distribution<int> type(0, 11), send(0, 3), command(0, 2), io(0, 2);
  std::uniform_int_distribution<std::uint32_t> word;
  const auto random_data = [&](DataType t) {
    Data d = empty_data(t);
    if (auto* p = std::get_if<Pose>(&d)) {
      *p = {value(rng), value(rng), value(rng), value(rng), value(rng),
            value(rng), value(rng), value(rng), word(rng),  word(rng)};
    } else if (auto* j = std::get_if<Joint>(&d)) {
      for (float& x : j->j) x = value(rng);
    } else if (auto* q = std::get_if<Pulse>(&d)) {
      for (std::int32_t& x : q->p) x = static_cast<std::int32_t>(word(rng));
    }
    return d;
  };
  for (int n = 0; n < 2000; ++n) {
    for (Direction dir : {Direction::to_controller, Direction::to_pc}) {
      Packet p;
      const std::array<Command, 3> commands{Command::null, Command::move, Command::end};
      p.command = commands[static_cast<std::size_t>(command(rng))];
      p.send_type = static_cast<DataType>(send(rng));
      p.recv_type = static_cast<DataType>(type(rng));
      p.reserve = static_cast<std::uint16_t>(word(rng));
      p.dat = random_data(dat_type(p, dir));
      p.send_io_type = static_cast<IoType>(io(rng));
      p.recv_io_type = static_cast<IoType>(io(rng));
      p.bit_top = static_cast<std::uint16_t>(word(rng));
      p.bit_mask = static_cast<std::uint16_t>(word(rng));
      p.io_data = static_cast<std::uint16_t>(word(rng));
      p.tcount = static_cast<std::uint16_t>(word(rng));
      p.ccount = word(rng);
      for (Extra& e : p.extra) {
        e.type = static_cast<DataType>(type(rng));
        e.reserve = static_cast<std::uint16_t>(word(rng));
        e.dat = random_data(e.type);
      }
      const auto bytes = encode(p, dir);
      const Decoded d = decode(bytes, dir);
      ASSERT_EQ(d.status, DecodeStatus::ok) << n;
      ASSERT_EQ(*d.packet, p) << n;
      ASSERT_EQ(encode(*d.packet, dir), bytes) << n;
    }
  }
}

TEST(MelfaPacket, DecodeRejectsWrongSizesCodesAndNonFinite) {
  const auto good = encode(distinct_reply(), Direction::to_pc);
  ASSERT_EQ(decode(good, Direction::to_pc).status, DecodeStatus::ok);
  for (std::size_t size : {0u, 1u, 195u}) {
    EXPECT_EQ(decode(std::span(good.data(), size), Direction::to_pc).status,
              DecodeStatus::wrong_size);
  }
  std::vector<std::uint8_t> longer(good.begin(), good.end());
  longer.push_back(0);
  EXPECT_EQ(decode(longer, Direction::to_pc).status, DecodeStatus::wrong_size);

  const auto patched = [&](std::size_t off, std::uint8_t v) {
    auto b = good;
    b[off] = v;
    return decode(b, Direction::to_pc).status;
  };
  EXPECT_EQ(patched(0, 2), DecodeStatus::bad_command);
  EXPECT_EQ(patched(2, 4), DecodeStatus::bad_send_type);
  EXPECT_EQ(patched(4, 12), DecodeStatus::bad_recv_type);
  EXPECT_EQ(patched(64, 12), DecodeStatus::bad_recv_type);    // RecvType1
  EXPECT_EQ(patched(152, 200), DecodeStatus::bad_recv_type);  // RecvType3
  EXPECT_EQ(patched(48, 3), DecodeStatus::bad_io_type);
  EXPECT_EQ(patched(50, 3), DecodeStatus::bad_io_type);

  const auto with_float = [&](std::size_t off, float v) {
    auto b = good;
    const auto u = std::bit_cast<std::uint32_t>(v);
    for (std::size_t i = 0; i < 4; ++i) b[off + i] = static_cast<std::uint8_t>(u >> (8 * i));
    return decode(b, Direction::to_pc).status;
  };
  EXPECT_EQ(with_float(8, std::numeric_limits<float>::quiet_NaN()), DecodeStatus::non_finite);
  EXPECT_EQ(with_float(28, std::numeric_limits<float>::infinity()), DecodeStatus::non_finite);
  EXPECT_EQ(with_float(96, -std::numeric_limits<float>::infinity()), DecodeStatus::non_finite);
  EXPECT_EQ(with_float(176, std::numeric_limits<float>::quiet_NaN()), DecodeStatus::non_finite);
  // Any bits are a valid pulse count, and sflg words are not floats.
  EXPECT_EQ(with_float(112, std::numeric_limits<float>::quiet_NaN()), DecodeStatus::ok);
  EXPECT_EQ(with_float(40, std::numeric_limits<float>::quiet_NaN()), DecodeStatus::ok);
  EXPECT_EQ(to_string(DecodeStatus::non_finite), "non_finite");
}

TEST(MelfaPacket, EncodeRefusesDataOfTheWrongType) {
  Packet p;
  p.recv_type = DataType::fb_joint;
  p.dat = Pose{};
  try {
    (void)encode(p, Direction::to_pc);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "mxt dat = pose data: type fb_joint needs joint data");
  }
  p.dat = Joint{};
  p.extra[1].type = DataType::none;
  p.extra[1].dat = Pulse{};
  try {
    (void)encode(p, Direction::to_pc);
    FAIL() << "no Error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "mxt dat2 = pulse data: type none needs no data");
  }
}

TEST(MelfaPacket, FindBlockLooksInDatThenTheExtras) {
  const Packet p = distinct_reply();
  EXPECT_EQ(find_block(p, DataType::fb_pose), &p.dat);
  EXPECT_EQ(find_block(p, DataType::fb_joint), &p.extra[0].dat);
  EXPECT_EQ(find_block(p, DataType::fpose), &p.extra[2].dat);
  EXPECT_EQ(find_block(p, DataType::fjoint), nullptr);
  EXPECT_EQ(find_block(p, DataType::none), nullptr);
}

TEST(MelfaPacket, RoundsToFiveDecimals) {
  EXPECT_DOUBLE_EQ(round5(1.234567), 1.23457);
  EXPECT_DOUBLE_EQ(round5(-1.234564), -1.23456);
  EXPECT_EQ(round5(4.9e-6), 0.0);
  EXPECT_FALSE(std::signbit(round5(-4.9e-6)));  // no negative zero
  EXPECT_DOUBLE_EQ(round5(5.1e-6), 1e-5);
  EXPECT_DOUBLE_EQ(round5(385.0000049), 385.0);
}

TEST(MelfaPacket, FixedXyzAnglesAreRzRyRx) {
  const double a = 0.3, b = -0.7, c = 2.1;
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(c, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(rotation_from_xyz(a, b, c).isApprox(Rz * Ry * Rx, 1e-14));
  // Fixed axes: a rotates about the base x first, so a vector on y turns toward z.
  EXPECT_TRUE((rotation_from_xyz(std::numbers::pi / 2, 0, 0) * Eigen::Vector3d::UnitY())
                  .isApprox(Eigen::Vector3d::UnitZ(), 1e-14));

  std::mt19937 rng{42};
  std::uniform_real_distribution<double> angle(-3.1, 3.1), pitch(-1.5, 1.5);
  for (int n = 0; n < 1000; ++n) {
    const Eigen::Vector3d abc(angle(rng), pitch(rng), angle(rng));
    const Eigen::Vector3d back =
        xyz_from_rotation(rotation_from_xyz(abc.x(), abc.y(), abc.z()), abc);
    ASSERT_TRUE(back.isApprox(abc, 1e-9)) << back.transpose() << " vs " << abc.transpose();
  }
}

TEST(MelfaPacket, AnglesStayContinuousAcrossPi) {
  // The RV-6S's tool pointing down has a = pi: a small turn must not jump to -pi.
  const double pi = std::numbers::pi;
  Eigen::Vector3d near(pi, 0, 0);
  for (double da : {-0.01, 0.0, 0.01, 0.02}) {
    const Eigen::Vector3d abc = xyz_from_rotation(rotation_from_xyz(pi + da, 0, 0), near);
    EXPECT_NEAR(abc.x(), pi + da, 1e-12);
    near = abc;
  }
  // The other solution (a + pi, pi - b, c + pi) is taken when it is nearer.
  const Eigen::Matrix3d R = rotation_from_xyz(0.2, 0.3, 0.4);
  const Eigen::Vector3d other = xyz_from_rotation(R, Eigen::Vector3d(0.2 + pi, pi - 0.3, 0.4 + pi));
  EXPECT_TRUE(other.isApprox(Eigen::Vector3d(0.2 + pi, pi - 0.3, 0.4 + pi), 1e-12));
  EXPECT_TRUE(rotation_from_xyz(other.x(), other.y(), other.z()).isApprox(R, 1e-12));
  // Gimbal lock: still a valid decomposition of R.
  const Eigen::Matrix3d L = rotation_from_xyz(0.5, pi / 2, 0.1);
  const Eigen::Vector3d l = xyz_from_rotation(L, Eigen::Vector3d(0, pi / 2, 0.1));
  EXPECT_TRUE(rotation_from_xyz(l.x(), l.y(), l.z()).isApprox(L, 1e-6));
}

TEST(MelfaPacket, PosesAreMillimetresAndRadians) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.379, -0.0125, 0.393);
  T.linear() = rotation_from_xyz(std::numbers::pi, 0.1, -0.2);
  Pose flags;
  flags.sflg1 = 7;
  const Pose p = to_mxt_pose(T, Eigen::Vector3d(3, 0, 0), flags);
  EXPECT_FLOAT_EQ(p.x, 379.0f);
  EXPECT_FLOAT_EQ(p.y, -12.5f);
  EXPECT_FLOAT_EQ(p.z, 393.0f);
  EXPECT_FLOAT_EQ(p.a, static_cast<float>(round5(std::numbers::pi)));
  EXPECT_FLOAT_EQ(p.b, 0.1f);
  EXPECT_FLOAT_EQ(p.c, -0.2f);
  EXPECT_EQ(p.sflg1, 7u);
  const Eigen::Isometry3d back = from_mxt_pose(p);
  EXPECT_LT((back.translation() - T.translation()).norm(), 1e-7);
  EXPECT_LT(Eigen::AngleAxisd(back.linear().transpose() * T.linear()).angle(), 1e-5);
}

}  // namespace
}  // namespace markerservo::mxt
