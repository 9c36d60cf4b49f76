#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "markerservo/core/sink.hpp"
#include "markerservo/core/sink_settings.hpp"

namespace markerservo {

/// The binary twist datagram (docs/sinks.md, "UDP twist stream"), all little-endian:
/// offset 0 magic "MSTW", 4 uint16 version (1), 6 uint16 size (80), 8 uint64 sequence,
/// 16 float64 time [s], 24 uint32 flags (bit 0 valid), 28 uint32 reserved (0),
/// 32 six float64 vx vy vz [m/s] wx wy wz [rad/s] in the robot's base frame.
inline constexpr std::array<std::uint8_t, 4> kTwistMagic{'M', 'S', 'T', 'W'};
inline constexpr std::uint16_t kTwistVersion = 1;
inline constexpr std::size_t kTwistBinarySize = 80;

/// The JSON datagram of a command: {"version": 1, "seq": N, "time": T [s], "valid": B,
/// "linear": [vx, vy, vz] [m/s], "angular": [wx, wy, wz] [rad/s]}, robot base frame.
[[nodiscard]] std::string encode_twist_json(const TwistCommand& command);

/// The binary datagram of a command (kTwistBinarySize bytes, layout above).
[[nodiscard]] std::vector<std::uint8_t> encode_twist_binary(const TwistCommand& command);

/// Reads either form back; std::nullopt for anything that is not a well-formed datagram of
/// version 1 (wrong magic, size or version, bad JSON, missing or mistyped fields) and for a
/// time or twist component that is NaN or infinite, valid or not.
[[nodiscard]] std::optional<TwistCommand> decode_twist(std::span<const std::uint8_t> datagram);

/// A UDP twist stream: one datagram per command to a host and port (loopback by default),
/// JSON or binary. Non-blocking: a datagram the socket cannot take now is dropped and
/// counted; no receiver (ICMP port unreachable, ECONNREFUSED) is not an error.
class UdpSink final : public Sink {
 public:
  /// Resolves `config.host` (a name or a numeric IPv4 or IPv6 address; a name may wait for
  /// DNS here, never in send()) and opens the socket.
  /// Throws Error naming sinks.udp.host when the host cannot be resolved or the socket not
  /// opened.
  explicit UdpSink(const UdpSinkSettings& config);
  ~UdpSink() override;
  UdpSink(const UdpSink&) = delete;
  UdpSink& operator=(const UdpSink&) = delete;

  /// "udp:HOST:PORT".
  [[nodiscard]] std::string name() const override;
  /// Sends the command's datagram, or drops it when the socket would block.
  void send(const TwistCommand& command) override;
  /// Sends a last datagram with valid false and a zero twist (sequence one past the last
  /// one sent), then closes the socket. Idempotent.
  void stop() override;

  /// Datagrams handed to the network.
  [[nodiscard]] std::uint64_t sent() const { return sent_; }
  /// Datagrams dropped (socket full, or an error other than no receiver).
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }

 private:
  bool binary_ = false;
  std::string name_;
  int fd_ = -1;
  std::uint64_t sent_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t last_sequence_ = 0;
  double last_time_ = 0;
};

}  // namespace markerservo
