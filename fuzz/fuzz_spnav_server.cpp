// libFuzzer target: arbitrary bytes from a space-mouse client into a running SpnavServer,
// through its socket, in writes of arbitrary sizes, with motion sent meanwhile. The server
// must neither crash nor hang, must disconnect the client once it hangs up, and must keep
// serving the next one (the parser alone: fuzz_spnav_protocol).
// Build and run with scripts/fuzz.sh SECONDS fuzz_spnav_server.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "markerservo/sinks/spnav_server.hpp"

namespace {

using Clock = std::chrono::steady_clock;

markerservo::SpnavServer& server() {
  static const std::string path = [] {
    std::string dir = "/tmp/markerservo-fuzz-XXXXXX";
    if (::mkdtemp(dir.data()) == nullptr) std::abort();
    return dir + "/spnav.sock";
  }();
  static markerservo::SpnavServer s(markerservo::SpnavSinkSettings{path, 350},
                                    markerservo::LimitsSettings{});
  return s;
}

int connect_to(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  if (fd < 0 || ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    std::abort();  // the server no longer accepts: a finding
  }
  return fd;
}

/// Reads what the server sent; false once it closed the connection.
bool drain(int fd) {
  char buffer[4096];
  while (true) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n > 0) continue;
    return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  markerservo::SpnavServer& s = server();
  if (size < 1) return 0;
  std::uint32_t state = data[0] * 2654435761u + 1;
  auto next = [&] {
    state = state * 1103515245u + 12345u;
    return state >> 16;
  };
  const int fd = connect_to(s.path());
  static std::uint64_t sequence = 0;
  bool open = true;
  for (std::size_t at = 1; at < size && open;) {
    const std::size_t n = std::min<std::size_t>(1 + next() % 96, size - at);
    const ssize_t w = ::send(fd, data + at, n, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w > 0) at += static_cast<std::size_t>(w);
    if (w < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) break;  // dropped
    if (next() % 4 == 0) {
      markerservo::TwistCommand c;
      c.sequence = sequence++;
      c.time_s = 0.01 * static_cast<double>(c.sequence);
      c.valid = next() % 2 == 0;
      for (int i = 0; i < 6; ++i) c.twist[i] = (static_cast<int>(next() % 201) - 100) * 0.005;
      s.send(c);
    }
    if (next() % 8 == 0) s.send_button(static_cast<int>(next() % 2), next() % 2 == 0);
    open = drain(fd);
  }
  ::shutdown(fd, SHUT_WR);
  // The server must close its end once the client has hung up, within a few seconds.
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  while (drain(fd)) {
    if (Clock::now() > deadline) __builtin_trap();
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 10);
  }
  ::close(fd);
  while (s.clients() != 0) {
    if (Clock::now() > deadline) __builtin_trap();
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  return 0;
}
