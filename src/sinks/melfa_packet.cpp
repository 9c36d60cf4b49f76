#include "markerservo/sinks/melfa_packet.hpp"

#include <fmt/format.h>

#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "markerservo/core/error.hpp"

namespace markerservo::mxt {
namespace {

// Little-endian by construction (shifts), whatever the host's byte order.
void put_u16(std::span<std::uint8_t> out, std::size_t off, std::uint16_t v) {
  out[off] = static_cast<std::uint8_t>(v & 0xffu);
  out[off + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put_u32(std::span<std::uint8_t> out, std::size_t off, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) out[off + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

void put_f32(std::span<std::uint8_t> out, std::size_t off, float v) {
  put_u32(out, off, std::bit_cast<std::uint32_t>(v));
}

std::uint16_t get_u16(std::span<const std::uint8_t> in, std::size_t off) {
  return static_cast<std::uint16_t>(in[off] | (in[off + 1] << 8));
}

std::uint32_t get_u32(std::span<const std::uint8_t> in, std::size_t off) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(in[off + i]) << (8 * i);
  return v;
}

float get_f32(std::span<const std::uint8_t> in, std::size_t off) {
  return std::bit_cast<float>(get_u32(in, off));
}

std::string_view type_name(DataType t) {
  switch (t) {
    case DataType::none:
      return "none";
    case DataType::pose:
      return "pose";
    case DataType::joint:
      return "joint";
    case DataType::pulse:
      return "pulse";
    case DataType::fpose:
      return "fpose";
    case DataType::fjoint:
      return "fjoint";
    case DataType::fpulse:
      return "fpulse";
    case DataType::fb_pose:
      return "fb_pose";
    case DataType::fb_joint:
      return "fb_joint";
    case DataType::fb_pulse:
      return "fb_pulse";
    case DataType::cmd_cur:
      return "cmd_cur";
    case DataType::fbk_cur:
      return "fbk_cur";
  }
  return "unknown";
}

std::string_view data_name(const Data& d) {
  switch (d.index()) {
    case 0:
      return "no";
    case 1:
      return "pose";
    case 2:
      return "joint";
    default:
      return "pulse";
  }
}

void put_data(std::span<std::uint8_t> out, std::size_t off, DataType t, const Data& d,
              std::string_view block) {
  if (d.index() != empty_data(t).index()) {
    throw Error(fmt::format("mxt {} = {} data: type {} needs {} data", block, data_name(d),
                            type_name(t), data_name(empty_data(t))));
  }
  if (const auto* p = std::get_if<Pose>(&d)) {
    const std::array<float, 8> f{p->x, p->y, p->z, p->a, p->b, p->c, p->l1, p->l2};
    for (std::size_t i = 0; i < 8; ++i) put_f32(out, off + 4 * i, f[i]);
    put_u32(out, off + 32, p->sflg1);
    put_u32(out, off + 36, p->sflg2);
  } else if (const auto* j = std::get_if<Joint>(&d)) {
    for (std::size_t i = 0; i < 8; ++i) put_f32(out, off + 4 * i, j->j[i]);
  } else if (const auto* q = std::get_if<Pulse>(&d)) {
    for (std::size_t i = 0; i < 8; ++i)
      put_u32(out, off + 4 * i, static_cast<std::uint32_t>(q->p[i]));
  }
  // monostate: the block stays zero (the buffer starts zeroed).
}

// Reads a block as type t; false when a float it holds is not finite.
bool get_data(std::span<const std::uint8_t> in, std::size_t off, DataType t, Data& d) {
  d = empty_data(t);
  if (auto* p = std::get_if<Pose>(&d)) {
    std::array<float, 8> f{};
    for (std::size_t i = 0; i < 8; ++i) {
      f[i] = get_f32(in, off + 4 * i);
      if (!std::isfinite(f[i])) return false;
    }
    *p = {f[0],
          f[1],
          f[2],
          f[3],
          f[4],
          f[5],
          f[6],
          f[7],
          get_u32(in, off + 32),
          get_u32(in, off + 36)};
  } else if (auto* j = std::get_if<Joint>(&d)) {
    for (std::size_t i = 0; i < 8; ++i) {
      j->j[i] = get_f32(in, off + 4 * i);
      if (!std::isfinite(j->j[i])) return false;
    }
  } else if (auto* q = std::get_if<Pulse>(&d)) {
    for (std::size_t i = 0; i < 8; ++i)
      q->p[i] = static_cast<std::int32_t>(get_u32(in, off + 4 * i));
  }
  return true;
}

bool valid_data_type(std::uint16_t v) { return v <= 11; }
bool valid_io_type(std::uint16_t v) { return v <= 2; }

double wrap_near(double angle, double near) {
  const double two_pi = 2 * std::numbers::pi;
  return angle + two_pi * std::round((near - angle) / two_pi);
}

}  // namespace

Data empty_data(DataType t) {
  switch (t) {
    case DataType::none:
      return std::monostate{};
    case DataType::pose:
    case DataType::fpose:
    case DataType::fb_pose:
      return Pose{};
    case DataType::joint:
    case DataType::fjoint:
    case DataType::fb_joint:
      return Joint{};
    default:
      return Pulse{};
  }
}

DataType dat_type(const Packet& p, Direction d) {
  return d == Direction::to_controller ? p.send_type : p.recv_type;
}

std::string_view to_string(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::ok:
      return "ok";
    case DecodeStatus::wrong_size:
      return "wrong_size";
    case DecodeStatus::bad_command:
      return "bad_command";
    case DecodeStatus::bad_send_type:
      return "bad_send_type";
    case DecodeStatus::bad_recv_type:
      return "bad_recv_type";
    case DecodeStatus::bad_io_type:
      return "bad_io_type";
    case DecodeStatus::non_finite:
      return "non_finite";
  }
  return "unknown";
}

std::array<std::uint8_t, kPacketSize> encode(const Packet& p, Direction d) {
  std::array<std::uint8_t, kPacketSize> bytes{};
  const std::span<std::uint8_t> out(bytes);
  put_u16(out, kOffCommand, static_cast<std::uint16_t>(p.command));
  put_u16(out, kOffSendType, static_cast<std::uint16_t>(p.send_type));
  put_u16(out, kOffRecvType, static_cast<std::uint16_t>(p.recv_type));
  put_u16(out, kOffReserve, p.reserve);
  put_data(out, kOffDat, dat_type(p, d), p.dat, "dat");
  put_u16(out, kOffSendIoType, static_cast<std::uint16_t>(p.send_io_type));
  put_u16(out, kOffRecvIoType, static_cast<std::uint16_t>(p.recv_io_type));
  put_u16(out, kOffBitTop, p.bit_top);
  put_u16(out, kOffBitMask, p.bit_mask);
  put_u16(out, kOffIoData, p.io_data);
  put_u16(out, kOffTCount, p.tcount);
  put_u32(out, kOffCCount, p.ccount);
  for (std::size_t i = 0; i < 3; ++i) {
    const Extra& e = p.extra[i];
    put_u16(out, kOffExtra[i], static_cast<std::uint16_t>(e.type));
    put_u16(out, kOffExtra[i] + 2, e.reserve);
    put_data(out, kOffExtra[i] + 4, e.type, e.dat, fmt::format("dat{}", i + 1));
  }
  return bytes;
}

Decoded decode(std::span<const std::uint8_t> in, Direction d) {
  if (in.size() != kPacketSize) return {DecodeStatus::wrong_size, std::nullopt};
  Packet p;
  const std::uint16_t command = get_u16(in, kOffCommand);
  if (command != 0 && command != 1 && command != 255) return {DecodeStatus::bad_command, {}};
  p.command = static_cast<Command>(command);
  const std::uint16_t send_type = get_u16(in, kOffSendType);
  if (send_type > 3) return {DecodeStatus::bad_send_type, {}};
  p.send_type = static_cast<DataType>(send_type);
  const std::uint16_t recv_type = get_u16(in, kOffRecvType);
  if (!valid_data_type(recv_type)) return {DecodeStatus::bad_recv_type, {}};
  p.recv_type = static_cast<DataType>(recv_type);
  p.reserve = get_u16(in, kOffReserve);
  const std::uint16_t send_io = get_u16(in, kOffSendIoType);
  const std::uint16_t recv_io = get_u16(in, kOffRecvIoType);
  if (!valid_io_type(send_io) || !valid_io_type(recv_io)) return {DecodeStatus::bad_io_type, {}};
  p.send_io_type = static_cast<IoType>(send_io);
  p.recv_io_type = static_cast<IoType>(recv_io);
  p.bit_top = get_u16(in, kOffBitTop);
  p.bit_mask = get_u16(in, kOffBitMask);
  p.io_data = get_u16(in, kOffIoData);
  p.tcount = get_u16(in, kOffTCount);
  p.ccount = get_u32(in, kOffCCount);
  for (std::size_t i = 0; i < 3; ++i) {
    const std::uint16_t t = get_u16(in, kOffExtra[i]);
    if (!valid_data_type(t)) return {DecodeStatus::bad_recv_type, {}};
    p.extra[i].type = static_cast<DataType>(t);
    p.extra[i].reserve = get_u16(in, kOffExtra[i] + 2);
  }
  if (!get_data(in, kOffDat, dat_type(p, d), p.dat)) return {DecodeStatus::non_finite, {}};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!get_data(in, kOffExtra[i] + 4, p.extra[i].type, p.extra[i].dat)) {
      return {DecodeStatus::non_finite, {}};
    }
  }
  return {DecodeStatus::ok, p};
}

const Data* find_block(const Packet& reply, DataType t) {
  if (t == DataType::none) return nullptr;
  if (reply.recv_type == t) return &reply.dat;
  for (const Extra& e : reply.extra) {
    if (e.type == t) return &e.dat;
  }
  return nullptr;
}

double round5(double v) {
  const double r = std::round(v * 1e5) / 1e5;
  return r == 0.0 ? 0.0 : r;  // no negative zero
}

Eigen::Matrix3d rotation_from_xyz(double a, double b, double c) {
  return (Eigen::AngleAxisd(c, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d xyz_from_rotation(const Eigen::Matrix3d& R, const Eigen::Vector3d& near) {
  // R = Rz(c) Ry(b) Rx(a): R(2,0) = -sin b, R(2,1) = cos b sin a, R(2,2) = cos b cos a,
  // R(1,0) = cos b sin c, R(0,0) = cos b cos c. The second solution is (a + pi, pi - b, c + pi).
  const double b1 = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  double a1 = 0, c1 = 0;
  if (std::hypot(R(0, 0), R(1, 0)) > 1e-9) {
    a1 = std::atan2(R(2, 1), R(2, 2));
    c1 = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock (b = +-90 deg): only a - c (or a + c) is defined; keep c at its near value.
    c1 = near.z();
    const Eigen::Matrix3d Rx = rotation_from_xyz(0, b1, c1).transpose() * R;
    a1 = std::atan2(Rx(2, 1), Rx(1, 1));
  }
  const std::array<Eigen::Vector3d, 2> candidates{
      Eigen::Vector3d(a1, b1, c1),
      Eigen::Vector3d(a1 + std::numbers::pi, std::numbers::pi - b1, c1 + std::numbers::pi)};
  Eigen::Vector3d best = candidates[0];
  double best_distance = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& cand : candidates) {
    Eigen::Vector3d w;
    for (Eigen::Index i = 0; i < 3; ++i) w[i] = wrap_near(cand[i], near[i]);
    const double distance = (w - near).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = w;
    }
  }
  return best;
}

Pose to_mxt_pose(const Eigen::Isometry3d& T_base_tool, const Eigen::Vector3d& near_abc,
                 const Pose& flags) {
  const Eigen::Vector3d p_mm = T_base_tool.translation() * 1000.0;
  const Eigen::Vector3d abc = xyz_from_rotation(T_base_tool.linear(), near_abc);
  Pose out = flags;
  out.x = static_cast<float>(round5(p_mm.x()));
  out.y = static_cast<float>(round5(p_mm.y()));
  out.z = static_cast<float>(round5(p_mm.z()));
  out.a = static_cast<float>(round5(abc.x()));
  out.b = static_cast<float>(round5(abc.y()));
  out.c = static_cast<float>(round5(abc.z()));
  return out;
}

Eigen::Isometry3d from_mxt_pose(const Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation_from_xyz(pose.a, pose.b, pose.c);
  T.translation() = Eigen::Vector3d(pose.x, pose.y, pose.z) / 1000.0;
  return T;
}

}  // namespace markerservo::mxt
