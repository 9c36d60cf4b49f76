#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "markerservo/core/pose.hpp"

namespace markerservo {

/// The spacenavd socket protocol as libspnav 1.0 speaks it (docs/sinks.md, "Space mouse"):
/// constants, the per-client state machine that parses what a client sends and answers it,
/// and the encoding of events. Pure: no sockets, no clock, so it can be fuzzed.
namespace spnav {

inline constexpr std::int32_t kRequestTag = 0x7faa0000;    ///< high half of every request type
inline constexpr std::int32_t kChangeProtocol = 0x5500;    ///< handshake: tag | this | version
inline constexpr int kMaxProtocol = 1;                     ///< highest protocol this server speaks
inline constexpr std::size_t kMessageSize = 32;            ///< events, requests, responses [bytes]
inline constexpr std::size_t kStringChunk = 24;            ///< string bytes per packet (data[0..5])
inline constexpr std::int32_t kStringContinued = 0x10000;  ///< data[6] flag on later packets
inline constexpr int kAxes = 6;                            ///< answered to DEV_NAXES
inline constexpr int kButtons = 2;                         ///< answered to DEV_NBUTTONS
inline constexpr int kDeviceType = 0x206;                  ///< SPNAV_DEV_SNAV (Space Navigator)
inline constexpr char kDeviceName[] = "markerservo visual space mouse";

/// Event types (data[0] of an event).
enum EventType : std::int32_t { kMotion = 0, kPress = 1, kRelease = 2 };

/// Event mask bits (SET_EVMASK / GET_EVMASK).
enum EventMask : std::uint32_t {
  kMaskMotion = 0x01,
  kMaskButton = 0x02,
  kMaskDevice = 0x04,
  kMaskConfig = 0x08,
  kMaskRawAxis = 0x10,
  kMaskRawButton = 0x20,
};

/// Request numbers (the low 16 bits of a request's type).
enum Request : std::int32_t {
  kSetName = 0x1000,
  kSetSens = 0x1001,
  kGetSens = 0x1002,
  kSetEvmask = 0x1003,
  kGetEvmask = 0x1004,
  kDevName = 0x2000,
  kDevPath = 0x2001,
  kDevNaxes = 0x2002,
  kDevNbuttons = 0x2003,
  kDevUsbid = 0x2004,
  kDevType = 0x2005,
  kCfgFirst = 0x3000,  ///< 0x3000..0x3fff: daemon configuration (refused, or fixed answers)
  kCfgGetSens = 0x3001,
  kCfgGetSensAxis = 0x3003,
  kCfgGetDeadzone = 0x3005,
  kCfgGetInvert = 0x3007,
  kCfgGetAxismap = 0x3009,
  kCfgGetBnmap = 0x300b,
  kCfgGetBnaction = 0x300d,
  kCfgGetKbmap = 0x300f,
  kCfgGetSwapyz = 0x3011,
  kCfgGetLed = 0x3013,
  kCfgGetGrab = 0x3015,
  kCfgSetSerdev = 0x3016,
  kCfgGetSerdev = 0x3017,
  kCfgGetRepeat = 0x3019,
  kCfgLast = 0x3fff,
};

/// The smallest and largest client sensitivity accepted (SET_SENS or a protocol-0 float);
/// anything else (NaN, 0, negative, huge) is refused and the sensitivity stays.
inline constexpr float kMinSensitivity = 1.0f / 64;
inline constexpr float kMaxSensitivity = 64.0f;

/// One connected client's side of the protocol: feed it the bytes the client sent, it
/// queues the answers and keeps the client's settings. A client starts in the handshake
/// state; it gets no events until its handshake came in (or handshake_timed_out() says the
/// client is an old protocol-0 one).
class Session {
 public:
  enum class State { handshake, protocol0, protocol1, violated };

  /// Parses `bytes` (any split of the stream is fine) and appends each answer to `out` as
  /// one message of 4 (handshake echo) or 32 bytes. Returns false once the client broke the
  /// protocol (a protocol-1 request whose type's high half is neither the request tag nor 0);
  /// it should then be dropped.
  bool feed(std::span<const std::uint8_t> bytes, std::vector<std::vector<std::uint8_t>>& out);

  /// No handshake came in time: the client is a protocol-0 one and gets events from now on.
  void handshake_timed_out();

  [[nodiscard]] State state() const { return state_; }
  /// True when events may be sent (handshake done or timed out, protocol not violated).
  [[nodiscard]] bool ready() const {
    return state_ == State::protocol0 || state_ == State::protocol1;
  }
  /// The client's sensitivity, a factor on every motion value (1 unless it set another).
  [[nodiscard]] float sensitivity() const { return sensitivity_; }
  /// The client's event mask (kMask* bits).
  [[nodiscard]] std::uint32_t event_mask() const { return evmask_; }
  /// The name the client gave with SET_NAME ("" until then), at most 256 bytes.
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  void handle_word(std::int32_t word, std::vector<std::vector<std::uint8_t>>& out);
  bool handle_request(const std::array<std::int32_t, 8>& q,
                      std::vector<std::vector<std::uint8_t>>& out);
  void set_sensitivity(float s);

  State state_ = State::handshake;
  std::vector<std::uint8_t> pending_;  // bytes of an incomplete message
  float sensitivity_ = 1.0f;
  std::uint32_t evmask_ = kMaskMotion | kMaskButton;
  std::string name_;
  std::string name_in_;          // SET_NAME chunks received so far
  std::int32_t name_left_ = -1;  // bytes still expected for SET_NAME, -1 when none
};

/// A MOTION event: x y z rx ry rz in counts and the period since the previous one [ms].
[[nodiscard]] std::vector<std::uint8_t> encode_motion(const std::array<std::int32_t, 6>& counts,
                                                      std::int32_t period_ms);

/// A PRESS (pressed true) or RELEASE event of button `button` (from 0).
[[nodiscard]] std::vector<std::uint8_t> encode_button(int button, bool pressed);

/// The response packets that carry `text` for string request `type` (the request's whole
/// type, tag included): 24 bytes per packet, data[6] the remaining length, kStringContinued
/// set on every packet after the first.
[[nodiscard]] std::vector<std::vector<std::uint8_t>> encode_string(std::int32_t type,
                                                                   const std::string& text);

/// The space-mouse values of a twist in the robot's base frame (REP-103: x forward, away
/// from the operator, y left, z up): spnav x (right) = -vy, y (up) = vz, z (away) = vx,
/// rx = -wy, ry = wz, rz = wx, each scaled so that `linear_speed` [m/s] or `angular_speed`
/// [rad/s] reads `full_scale` counts, clamped to +-full_scale, then multiplied by
/// `sensitivity` and rounded to the nearest count. The inverse of ROS's spacenav_node map.
[[nodiscard]] std::array<std::int32_t, 6> motion_counts(const Vector6d& twist_robot,
                                                        double linear_speed, double angular_speed,
                                                        int full_scale, double sensitivity = 1.0);

}  // namespace spnav
}  // namespace markerservo
