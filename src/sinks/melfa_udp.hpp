#pragma once
// A small non-blocking IPv4 UDP socket for the MXT sink and simulator (private to src/).

#include <netinet/in.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace markerservo::detail {

/// An IPv4 address and port.
struct UdpAddress {
  sockaddr_in addr{};
  [[nodiscard]] std::string text() const;
  [[nodiscard]] std::uint16_t port() const;
  bool operator==(const UdpAddress& o) const;
};

/// Resolves host (IPv4 literal or name) and port; throws Error naming `key` when it cannot.
[[nodiscard]] UdpAddress resolve_ipv4(const std::string& host, int port, const std::string& key);

/// One received datagram.
struct Datagram {
  std::vector<std::uint8_t> bytes;
  UdpAddress from;
  /// When the kernel received it (with enable_timestamps(); CLOCK_REALTIME).
  std::optional<std::chrono::system_clock::time_point> kernel_time;
};

/// A non-blocking UDP socket; closes in the destructor.
class UdpSocket {
 public:
  /// An unbound socket (the kernel picks a port on the first send).
  UdpSocket();
  /// A socket bound to `local` (port 0: an ephemeral port), SO_REUSEADDR set. Throws Error.
  explicit UdpSocket(const UdpAddress& local);
  ~UdpSocket();
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  /// The bound local address.
  [[nodiscard]] UdpAddress local() const;

  /// Sends one datagram; false when the kernel refused it (never blocks, never throws).
  bool send_to(std::span<const std::uint8_t> bytes, const UdpAddress& to);

  /// Fixes the only peer (connect(2)): send() goes to it and the kernel drops datagrams
  /// from any other address. Throws Error naming `key` when the kernel refuses.
  void connect(const UdpAddress& peer, const std::string& key);

  /// Sends one datagram to the connected peer; false when the kernel refused it.
  bool send(std::span<const std::uint8_t> bytes);

  /// Asks the kernel to stamp each received datagram (SO_TIMESTAMPNS): a receive time free
  /// of the reader's scheduling, for measurements.
  void enable_timestamps();

  /// Waits at most `timeout` for the socket to become readable; true when it is.
  bool wait_readable(std::chrono::nanoseconds timeout);

  /// One datagram if one is queued (never blocks). Datagrams longer than `max_size` arrive
  /// truncated with their real size kept in bytes.size() capped at max_size + 1, so an
  /// oversized packet is still seen as the wrong size.
  std::optional<Datagram> receive(std::size_t max_size = 2048);

 private:
  int fd_ = -1;
};

}  // namespace markerservo::detail
