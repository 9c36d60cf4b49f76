#pragma once
// A UDP receiver on loopback for the CLI tests that run `markerservo run --sink udp:...`.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "markerservo/sinks/udp_sink.hpp"

namespace markerservo::test {

/// Binds 127.0.0.1 on a free port with a 4 MiB receive buffer, so a whole run's datagrams
/// wait until the test reads them.
struct UdpReceiver {
  int fd = -1;
  int port = 0;
  UdpReceiver() {
    fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    EXPECT_GE(fd, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    socklen_t len = sizeof addr;
    EXPECT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
    int buffer = 1 << 22;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    port = ntohs(addr.sin_port);
  }
  ~UdpReceiver() { ::close(fd); }
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  /// The next datagram decoded (nullopt: it was not a command), waiting at most `timeout_ms`;
  /// nullopt when none came.
  std::optional<TwistCommand> next(int timeout_ms) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    return receive(0);
  }

  /// Every datagram waiting now, each decoded (nullopt where it was not a command).
  std::vector<std::optional<TwistCommand>> drain() {
    std::vector<std::optional<TwistCommand>> all;
    std::vector<std::uint8_t> bytes(2048);
    for (;;) {
      const ssize_t n = ::recv(fd, bytes.data(), bytes.size(), MSG_DONTWAIT);
      if (n <= 0) break;
      all.push_back(
          decode_twist(std::span<const std::uint8_t>(bytes.data(), static_cast<std::size_t>(n))));
    }
    return all;
  }

 private:
  std::optional<TwistCommand> receive(int flags) {
    std::vector<std::uint8_t> bytes(2048);
    const ssize_t n = ::recv(fd, bytes.data(), bytes.size(), flags);
    if (n <= 0) return std::nullopt;
    return decode_twist(std::span<const std::uint8_t>(bytes.data(), static_cast<std::size_t>(n)));
  }
};

}  // namespace markerservo::test
