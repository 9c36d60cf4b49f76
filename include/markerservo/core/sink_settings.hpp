#pragma once

#include <array>
#include <cstddef>
#include <string>

#include "markerservo/core/enum_names.hpp"

// The sinks' settings live in the core, beside the Sink interface, not in sinks/: Config (and
// the reader that checks sinks.* also in a build without DDS) is the core's, and the core must
// not include a header of the sinks.

namespace markerservo {

/// The space-mouse drop-in (SpnavServer): where its socket is and what full deflection reads.
struct SpnavSinkSettings {
  /// Socket path; `auto` is $XDG_RUNTIME_DIR/markerservo-spnav.sock, or without
  /// XDG_RUNTIME_DIR ${TMPDIR:-/tmp}/markerservo-UID/spnav.sock in a directory of mode 0700
  /// that the server creates and checks (see resolve_spnav_socket).
  std::string socket = "auto";
  int full_scale = 350;  ///< counts sent at limits.linear_speed / limits.angular_speed [counts]
  bool operator==(const SpnavSinkSettings&) const = default;
};

/// The UDP twist stream's datagram format (docs/sinks.md, "UDP twist stream").
enum class UdpFormat {
  json,    ///< one JSON object per datagram
  binary,  ///< an 80-byte little-endian record
};

/// sinks.udp.format's names.
constexpr std::array<EnumName<UdpFormat>, 2> enum_names(UdpFormat) {
  return {{{UdpFormat::json, "json"}, {UdpFormat::binary, "binary"}}};
}
static_assert(enum_names_valid<UdpFormat>());

/// The UDP twist stream (UdpSink).
struct UdpSinkSettings {
  std::string host = "127.0.0.1";      ///< receiver: a host name or a numeric IPv4 / IPv6 address
  int port = 47800;                    ///< receiver's UDP port
  UdpFormat format = UdpFormat::json;  ///< what each datagram holds
  bool operator==(const UdpSinkSettings&) const = default;
};

/// The longest ROS 2 topic name the DDS sink takes [characters].
inline constexpr std::size_t kMaxRosTopicLength = 200;

/// Whether `ros_topic` is an absolute ROS 2 topic name: "/" followed by tokens of letters,
/// digits and underscores separated by single "/", no token starting with a digit, no
/// trailing "/", at most 200 characters (e.g. "/servo_node/delta_twist_cmds").
[[nodiscard]] bool is_ros_topic_name(const std::string& ros_topic);

/// The rule is_ros_topic_name() checks, worded for error messages.
[[nodiscard]] const std::string& ros_topic_name_rule();

/// The largest DDS domain id (the RTPS port mapping's limit, as ROS_DOMAIN_ID's).
inline constexpr int kMaxDdsDomainId = 232;

/// The rule for DdsSinkSettings::rate_hz, worded for error messages.
inline constexpr const char* kDdsRateRule = "must be 0 (every command) or a number in [1, 1000]";

/// The ROS 2 sink: geometry_msgs/msg/TwistStamped over DDS (docs/sinks.md, "ROS 2 (DDS)").
struct DdsSinkSettings {
  /// Absolute ROS 2 topic name; the DDS topic is "rt" + topic. The default is MoveIt Servo's
  /// twist input (its node servo_node, its topic ~/delta_twist_cmds).
  std::string topic = "/servo_node/delta_twist_cmds";
  std::string frame_id = "base_link";  ///< header.frame_id: the frame of the twist, the robot base
  int domain_id = 0;                   ///< DDS domain, what ROS 2 calls ROS_DOMAIN_ID, 0..232
  double rate_hz = 0;  ///< publications per second [Hz], 1..1000; 0: every command (robot.rate_hz)
  bool operator==(const DdsSinkSettings&) const = default;
};

/// A Mitsubishi MELFA controller driven by real-time external control (MXT) over UDP
/// (docs/melfa.md): the `sinks.melfa` section.
struct MelfaSinkSettings {
  std::string host = "127.0.0.1";  ///< the controller's IPv4 address or host name
  int port = 10000;                ///< the controller's UDP port (MXT listens on 10000)
  /// The controller's MXT cycle [ms]: 7.11 on CR750/CR751 and CR800-Q, 3.5 on CR800-R/D.
  double cycle_ms = 7.11;
  /// A reply is waited for this many cycles before the cycle counts as missed [cycles].
  double reply_timeout_cycles = 2.0;
  /// Consecutive missed replies after which the sink stops commanding motion [cycles].
  int max_missed = 10;
  /// The Mxt filter of the controller program (`Mxt 1,0,<filter_ms>`) [ms]; the sink sends
  /// nothing of it, the simulator applies it, docs/melfa.md's program must use the same.
  double filter_ms = 10.0;
  /// A twist older than this (no send() since) counts as zero [ms].
  double command_timeout_ms = 100.0;
  /// The target is never stepped further than this from the feedback (no windup when the
  /// robot cannot follow) [mm].
  double max_deviation_mm = 50.0;
  /// The same for the orientation [deg].
  double max_deviation_deg = 10.0;
  bool operator==(const MelfaSinkSettings&) const = default;
};

/// The sinks' own settings, one struct per sink: the `sinks` section.
struct SinksSettings {
  SpnavSinkSettings spnav;
  UdpSinkSettings udp;
  DdsSinkSettings dds;
  MelfaSinkSettings melfa;
  bool operator==(const SinksSettings&) const = default;
};

}  // namespace markerservo
