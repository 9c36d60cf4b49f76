// Receives markerservo's UDP twist stream and prints each command (docs/sinks.md, "UDP twist
// stream"). Both datagram forms, JSON and binary, are read with markerservo::decode_twist.
//
//   01_udp_receiver [PORT [BIND_ADDRESS [COUNT]]]     defaults: 47800 127.0.0.1, forever
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>

#include "markerservo/sinks/udp_sink.hpp"

int main(int argc, char** argv) {
  const int port = argc > 1 ? std::atoi(argv[1]) : 47800;
  const std::string address = argc > 2 ? argv[2] : "127.0.0.1";
  const long count = argc > 3 ? std::atol(argv[3]) : -1;
  sockaddr_in at{};
  at.sin_family = AF_INET;
  at.sin_port = htons(static_cast<std::uint16_t>(port));
  if (port < 1 || port > 65535 || inet_pton(AF_INET, address.c_str(), &at.sin_addr) != 1) {
    std::fprintf(stderr, "usage: %s [PORT [BIND_ADDRESS [COUNT]]]\n", argv[0]);
    return 2;
  }
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0 || bind(fd, reinterpret_cast<const sockaddr*>(&at), sizeof at) != 0) {
    std::fprintf(stderr, "cannot listen on %s:%d: %s\n", address.c_str(), port,
                 std::strerror(errno));
    return 1;
  }
  std::printf("listening on %s:%d\n", address.c_str(), port);
  std::fflush(stdout);
  std::uint8_t buffer[2048];
  for (long n = 0; count < 0 || n < count; ++n) {
    const ssize_t got = recv(fd, buffer, sizeof buffer, 0);
    if (got < 0) break;
    const auto c = markerservo::decode_twist(std::span(buffer, static_cast<std::size_t>(got)));
    if (!c) {
      std::printf("not a twist datagram (%zd bytes)\n", got);
    } else {
      const auto& v = c->twist;
      std::printf(
          "seq %llu  t %.3f s  %s  v [%+.4f %+.4f %+.4f] m/s  w [%+.4f %+.4f %+.4f] rad/s\n",
          static_cast<unsigned long long>(c->sequence), c->time_s, c->valid ? "valid  " : "INVALID",
          v[0], v[1], v[2], v[3], v[4], v[5]);
    }
    std::fflush(stdout);
  }
  close(fd);
  return 0;
}
