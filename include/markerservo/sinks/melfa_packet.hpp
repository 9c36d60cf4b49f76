#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <variant>

namespace markerservo {

/// Mitsubishi MELFA real-time external control (MXT): the MXTCMD packet, 196 bytes,
/// little-endian, encoded and decoded field by field (docs/melfa.md, "The packet";
/// /work/shared/reference/melfa-mxt.md is the source of every offset and code).
namespace mxt {

inline constexpr std::size_t kPacketSize = 196;       ///< bytes of one MXTCMD packet
inline constexpr std::size_t kDataSize = 40;          ///< bytes of one `dat` block
inline constexpr std::uint16_t kDefaultPort = 10000;  ///< the controller's UDP port

/// Byte offsets of the fields, as in the notes.
inline constexpr std::size_t kOffCommand = 0, kOffSendType = 2, kOffRecvType = 4, kOffReserve = 6,
                             kOffDat = 8, kOffSendIoType = 48, kOffRecvIoType = 50, kOffBitTop = 52,
                             kOffBitMask = 54, kOffIoData = 56, kOffTCount = 58, kOffCCount = 60;
/// Offsets of the extra blocks i = 0, 1, 2 (RecvType1..3): type u16, reserve u16, dat.
inline constexpr std::array<std::size_t, 3> kOffExtra{64, 108, 152};

/// Command codes.
enum class Command : std::uint16_t { null = 0, move = 1, end = 255 };

/// Data type codes of SendType / RecvType. SendType uses none..pulse only.
enum class DataType : std::uint16_t {
  none = 0,
  pose = 1,      ///< commanded pose
  joint = 2,     ///< commanded joints
  pulse = 3,     ///< commanded encoder pulses
  fpose = 4,     ///< pose after the controller's filter
  fjoint = 5,    ///< joints after the filter
  fpulse = 6,    ///< pulses after the filter
  fb_pose = 7,   ///< feedback (encoder) pose
  fb_joint = 8,  ///< feedback joints
  fb_pulse = 9,  ///< feedback pulses
  cmd_cur = 10,  ///< commanded motor current (layout not known: kept as 8 x i32)
  fbk_cur = 11,  ///< feedback motor current (layout not known: kept as 8 x i32)
};

/// I/O type codes of SendIOType / RecvIOType.
enum class IoType : std::uint16_t { none = 0, out = 1, in = 2 };

/// A pose: x, y, z [mm], fixed X-Y-Z angles a, b, c [rad] with R = Rz(c) Ry(b) Rx(a), the
/// additional axes l1, l2, the structure flags sflg1, sflg2 (the arm's posture).
struct Pose {
  float x = 0, y = 0, z = 0;  ///< position [mm]
  float a = 0, b = 0, c = 0;  ///< fixed X-Y-Z angles [rad]
  float l1 = 0, l2 = 0;       ///< additional axes (unused here)
  std::uint32_t sflg1 = 0;    ///< structure flag 1 (posture)
  std::uint32_t sflg2 = 0;    ///< structure flag 2 (multi-turn)
  bool operator==(const Pose&) const = default;
};

/// Joint angles j1..j8 [rad].
struct Joint {
  std::array<float, 8> j{};
  bool operator==(const Joint&) const = default;
};

/// Encoder counts p1..p8 (also used for the two motor-current types).
struct Pulse {
  std::array<std::int32_t, 8> p{};
  bool operator==(const Pulse&) const = default;
};

/// One 40-byte `dat` block: what it holds follows from its type code (none: zeros).
using Data = std::variant<std::monostate, Pose, Joint, Pulse>;

/// The variant alternative a type code uses: 0 monostate, pose-like Pose, joint-like Joint,
/// pulse-like and currents Pulse. Precondition: t is one of the DataType codes.
[[nodiscard]] Data empty_data(DataType t);

/// One extra feedback block of the reply (RecvType1..3 and dat1..3).
struct Extra {
  DataType type = DataType::none;
  std::uint16_t reserve = 0;
  Data dat;
  bool operator==(const Extra&) const = default;
};

/// The MXTCMD packet, in both directions. To the controller `dat` holds the SendType's data
/// (the target); in the reply it holds the RecvType's (the feedback).
struct Packet {
  Command command = Command::null;
  DataType send_type = DataType::none;
  DataType recv_type = DataType::none;
  std::uint16_t reserve = 0;
  Data dat;
  IoType send_io_type = IoType::none;
  IoType recv_io_type = IoType::none;
  std::uint16_t bit_top = 0;
  std::uint16_t bit_mask = 0;
  std::uint16_t io_data = 0;
  std::uint16_t tcount = 0;  ///< the controller's timeout counter
  std::uint32_t ccount = 0;  ///< incremented by the PC on each send, echoed in the reply
  std::array<Extra, 3> extra{};
  bool operator==(const Packet&) const = default;
};

/// Which way a packet travels: it decides which type code describes `dat`.
enum class Direction {
  to_controller,  ///< `dat` holds send_type's data
  to_pc,          ///< `dat` holds recv_type's data (the reply)
};

/// The type code that describes `dat` in direction d.
[[nodiscard]] DataType dat_type(const Packet& p, Direction d);

/// Why a datagram is not a valid packet.
enum class DecodeStatus {
  ok,
  wrong_size,     ///< not exactly 196 bytes
  bad_command,    ///< Command not 0, 1 or 255
  bad_send_type,  ///< SendType not 0..3
  bad_recv_type,  ///< a RecvType not 0..11
  bad_io_type,    ///< an I/O type not 0..2
  non_finite,     ///< a float that `dat` holds is NaN or infinite
};

/// Short lower-case name of a status, e.g. "wrong_size".
[[nodiscard]] std::string_view to_string(DecodeStatus s);

/// A decoded packet, or why there is none.
struct Decoded {
  DecodeStatus status = DecodeStatus::ok;
  std::optional<Packet> packet;  ///< set exactly when status == ok
};

/// Encodes a packet to its 196 bytes, field by field, little-endian. Precondition: every
/// `dat` holds the alternative of its type code (empty_data()); otherwise throws Error naming
/// the block ("mxt dat1 = pose data: type fb_joint needs joint data").
[[nodiscard]] std::array<std::uint8_t, kPacketSize> encode(const Packet& p, Direction d);

/// Decodes a datagram: checks the size, every code, and that every float the blocks hold
/// is finite. Never throws and reads nothing beyond `bytes` (garbage is an expected input).
[[nodiscard]] Decoded decode(std::span<const std::uint8_t> bytes, Direction d);

/// The `dat` or extra block of a reply that holds type t, if any: dat first, then dat1..3.
[[nodiscard]] const Data* find_block(const Packet& reply, DataType t);

/// Rounds v to 5 decimals, as a CR800-D user did to cure error H0117 (tiny oscillations
/// near zero on J4..J6): values below 5e-6 in magnitude become exactly 0.
[[nodiscard]] double round5(double v);

/// The rotation of fixed X-Y-Z angles a, b, c [rad]: R = Rz(c) Ry(b) Rx(a).
[[nodiscard]] Eigen::Matrix3d rotation_from_xyz(double a, double b, double c);

/// Fixed X-Y-Z angles [rad] of R, of its two solutions the one nearest `near` (each angle
/// shifted by a multiple of 2 pi toward near, so a sequence of angles has no 2 pi jumps).
/// Precondition: R a rotation matrix.
[[nodiscard]] Eigen::Vector3d xyz_from_rotation(
    const Eigen::Matrix3d& R, const Eigen::Vector3d& near = Eigen::Vector3d::Zero());

/// The MXT pose of T_base_tool [m] ([mm] and [rad] in the packet), angles nearest `near_abc`
/// [rad], each value rounded by round5(); flags copied from `flags`.
[[nodiscard]] Pose to_mxt_pose(const Eigen::Isometry3d& T_base_tool,
                               const Eigen::Vector3d& near_abc, const Pose& flags = {});

/// T_base_tool [m] of an MXT pose ([mm], [rad]).
[[nodiscard]] Eigen::Isometry3d from_mxt_pose(const Pose& pose);

}  // namespace mxt
}  // namespace markerservo
