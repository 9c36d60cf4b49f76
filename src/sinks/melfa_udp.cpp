#include "melfa_udp.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "markerservo/core/error.hpp"

namespace markerservo::detail {

std::string UdpAddress::text() const {
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &addr.sin_addr, buf, sizeof buf);
  return fmt::format("{}:{}", buf, port());
}

std::uint16_t UdpAddress::port() const { return ntohs(addr.sin_port); }

bool UdpAddress::operator==(const UdpAddress& o) const {
  return addr.sin_addr.s_addr == o.addr.sin_addr.s_addr && addr.sin_port == o.addr.sin_port;
}

UdpAddress resolve_ipv4(const std::string& host, int port, const std::string& key) {
  if (port < 0 || port > 65535) {
    throw Error(fmt::format("{} port = {}: must be an integer in [0, 65535]", key, port));
  }
  UdpAddress out;
  out.addr.sin_family = AF_INET;
  out.addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &out.addr.sin_addr) == 1) return out;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &found);
  if (rc != 0 || found == nullptr) {
    throw Error(
        fmt::format("{} = {}: must be an IPv4 address or a host name that resolves to one "
                    "({})",
                    key, host, gai_strerror(rc)));
  }
  std::memcpy(&out.addr.sin_addr, &reinterpret_cast<sockaddr_in*>(found->ai_addr)->sin_addr,
              sizeof out.addr.sin_addr);
  freeaddrinfo(found);
  return out;
}

namespace {

int open_socket() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw Failure(fmt::format("udp socket: cannot open ({})", std::strerror(errno)));
  return fd;
}

}  // namespace

UdpSocket::UdpSocket() : fd_(open_socket()) {}

UdpSocket::UdpSocket(const UdpAddress& local) : fd_(open_socket()) {
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local.addr), sizeof local.addr) != 0) {
    const int err = errno;
    ::close(fd_);
    throw Failure(fmt::format("udp bind = {}: cannot bind ({})", local.text(), std::strerror(err)));
  }
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpAddress UdpSocket::local() const {
  UdpAddress out;
  socklen_t len = sizeof out.addr;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&out.addr), &len);
  return out;
}

bool UdpSocket::send_to(std::span<const std::uint8_t> bytes, const UdpAddress& to) {
  const ssize_t n = ::sendto(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&to.addr), sizeof to.addr);
  return n == static_cast<ssize_t>(bytes.size());
}

void UdpSocket::connect(const UdpAddress& peer, const std::string& key) {
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer.addr), sizeof peer.addr) != 0) {
    throw Failure(fmt::format("{} = {}: cannot connect a UDP socket to it ({})", key, peer.text(),
                              std::strerror(errno)));
  }
}

bool UdpSocket::send(std::span<const std::uint8_t> bytes) {
  const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  return n == static_cast<ssize_t>(bytes.size());
}

bool UdpSocket::wait_readable(std::chrono::nanoseconds timeout) {
  if (timeout < std::chrono::nanoseconds::zero()) timeout = std::chrono::nanoseconds::zero();
  pollfd p{fd_, POLLIN, 0};
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(timeout.count() % 1'000'000'000);
  const int rc = ::ppoll(&p, 1, &ts, nullptr);
  return rc > 0 && (p.revents & POLLIN) != 0;
}

void UdpSocket::enable_timestamps() {
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
}

std::optional<Datagram> UdpSocket::receive(std::size_t max_size) {
  Datagram d;
  d.bytes.resize(max_size + 1);
  for (;;) {
    iovec iov{d.bytes.data(), d.bytes.size()};
    alignas(cmsghdr) char control[128];
    msghdr m{};
    m.msg_name = &d.from.addr;
    m.msg_namelen = sizeof d.from.addr;
    m.msg_iov = &iov;
    m.msg_iovlen = 1;
    m.msg_control = control;
    m.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &m, MSG_TRUNC);
    if (n >= 0) {
      d.bytes.resize(std::min(static_cast<std::size_t>(n), max_size + 1));
      for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          d.kernel_time = std::chrono::system_clock::time_point(
              std::chrono::duration_cast<std::chrono::system_clock::duration>(
                  std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec)));
        }
      }
      return d;
    }
    // ICMP errors from an earlier send (port unreachable) surface here: skip them.
    if (errno == ECONNREFUSED || errno == EINTR) continue;
    return std::nullopt;
  }
}

}  // namespace markerservo::detail
