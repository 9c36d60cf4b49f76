#include "markerservo/sinks/spnav_server.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/sinks/spnav_protocol.hpp"

namespace markerservo {
namespace {

using Clock = std::chrono::steady_clock;

/// Messages a client may have waiting beyond what its socket holds; more and it is dropped.
/// The kernel holds a few hundred small messages on top, so a client that reads at all
/// never comes near; one that stopped reading is dropped within seconds of motion.
constexpr std::size_t kMaxQueued = 128;
/// A client that sent no handshake by then is taken for a protocol-0 one. libspnav sends its
/// handshake right after connecting, so this only delays events to old clients.
constexpr auto kHandshakeWait = std::chrono::milliseconds(1000);
/// Bytes read from one client per round, so a flooding client cannot hold the thread.
constexpr std::size_t kReadChunk = 4096;

std::string errno_text() { return std::strerror(errno); }

sockaddr_un address_of(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  return a;
}

}  // namespace

namespace {

/// XDG_RUNTIME_DIR when it is set to an absolute path, else nullptr.
const char* runtime_dir() {
  const char* runtime = std::getenv("XDG_RUNTIME_DIR");
  return runtime != nullptr && runtime[0] == '/' ? runtime : nullptr;
}

/// The private directory of `auto` without XDG_RUNTIME_DIR: ${TMPDIR:-/tmp}/markerservo-UID.
std::string fallback_dir() {
  const char* tmp = std::getenv("TMPDIR");
  std::string base = tmp != nullptr && tmp[0] == '/' ? tmp : "/tmp";
  while (base.size() > 1 && base.back() == '/') base.pop_back();
  return fmt::format("{}/markerservo-{}", base, ::getuid());
}

}  // namespace

std::string resolve_spnav_socket(const std::string& socket) {
  if (socket != "auto") return socket;
  if (const char* runtime = runtime_dir()) return std::string(runtime) + "/markerservo-spnav.sock";
  return fallback_dir() + "/spnav.sock";
}

void ensure_private_directory(const std::string& dir, const std::string& key) {
  const auto refuse = [&](const std::string& what) {
    throw Error(fmt::format(
        "{}: {} {}; it must be a directory (not a symbolic link) owned by uid {} with mode "
        "0700, so that no other user can reach or replace the socket: remove it, or set "
        "XDG_RUNTIME_DIR or sinks.spnav.socket",
        key, dir, what, ::getuid()));
  };
  if (::mkdir(dir.c_str(), S_IRWXU) == 0) {
    // Ours and new: the umask may have taken bits away, never added any.
    if (::chmod(dir.c_str(), S_IRWXU) != 0) refuse("cannot be set to mode 0700: " + errno_text());
  } else if (errno != EEXIST) {
    refuse("cannot be created: " + errno_text());
  }
  // lstat, not stat: a symbolic link planted by another user must not lead elsewhere.
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) refuse("cannot be examined: " + errno_text());
  if (S_ISLNK(st.st_mode)) refuse("is a symbolic link");
  if (!S_ISDIR(st.st_mode)) refuse("is not a directory");
  if (st.st_uid != ::getuid()) refuse(fmt::format("is owned by uid {}", st.st_uid));
  const unsigned mode = st.st_mode & 07777;
  if (mode != S_IRWXU) refuse(fmt::format("has mode {:04o}", mode));
}

struct SpnavServer::Impl {
  struct Client {
    int fd = -1;
    spnav::Session session;
    std::deque<std::vector<std::uint8_t>> queue;
    Clock::time_point since;
    bool dead = false;
  };

  std::string path;
  std::string key;  // "sinks.spnav.socket = PATH" for messages
  int full_scale = 350;
  double linear_speed = 1;
  double angular_speed = 1;
  int listen_fd = -1;
  int wake_fd = -1;
  std::thread thread;
  std::atomic<bool> running{false};

  mutable std::mutex mutex;  // guards everything below
  std::vector<std::unique_ptr<Client>> clients;
  bool stopped = false;
  bool at_rest = true;
  bool have_last_time = false;
  double last_motion_time = 0;
  std::uint64_t accepted = 0;
  std::uint64_t dropped = 0;

  /// Writes what the socket takes. Each message goes in its own send(), which a stream
  /// socket takes whole or not at all for 32 bytes, so libspnav's 32-byte reads stay aligned.
  void flush(Client& c) {
    while (!c.dead && !c.queue.empty()) {
      const std::vector<std::uint8_t>& m = c.queue.front();
      const ssize_t n = ::send(c.fd, m.data(), m.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n == static_cast<ssize_t>(m.size())) {
        c.queue.pop_front();
      } else if (n >= 0) {
        c.queue.front().erase(m.begin(), m.begin() + n);
        return;
      } else if (errno == EINTR) {
        continue;
      } else if (errno == EAGAIN || errno == EWOULDBLOCK) {
        return;
      } else {
        c.dead = true;  // hung up
      }
    }
  }

  void enqueue(Client& c, std::vector<std::uint8_t> message) {
    if (c.dead) return;
    if (c.queue.size() >= kMaxQueued) flush(c);  // the client may have read meanwhile
    if (c.queue.size() >= kMaxQueued) {
      c.dead = true;
      ++dropped;
      return;
    }
    c.queue.push_back(std::move(message));
  }

  void accept_all() {
    for (int i = 0; i < 16; ++i) {
      const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;
      auto c = std::make_unique<Client>();
      c->fd = fd;
      c->since = Clock::now();
      clients.push_back(std::move(c));
      ++accepted;
    }
  }

  void read_from(Client& c) {
    std::uint8_t buffer[kReadChunk];
    const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, MSG_DONTWAIT);
    if (n == 0) {
      c.dead = true;  // hung up
      return;
    }
    if (n < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) c.dead = true;
      return;
    }
    std::vector<std::vector<std::uint8_t>> answers;
    const bool ok = c.session.feed({buffer, static_cast<std::size_t>(n)}, answers);
    for (auto& a : answers) enqueue(c, std::move(a));
    if (!ok && !c.dead) {
      c.dead = true;
      ++dropped;
    }
    flush(c);
  }

  void serve() {
    std::vector<pollfd> fds;
    while (running.load()) {
      fds.clear();
      fds.push_back({wake_fd, POLLIN, 0});
      fds.push_back({listen_fd, POLLIN, 0});
      {
        std::lock_guard lock(mutex);
        for (const auto& c : clients) {
          const short events = static_cast<short>(POLLIN | (c->queue.empty() ? 0 : POLLOUT));
          fds.push_back({c->fd, events, 0});
        }
      }
      // A short timeout so that handshake deadlines are noticed without a wake-up.
      if (::poll(fds.data(), fds.size(), 50) < 0 && errno != EINTR) return;
      std::lock_guard lock(mutex);
      if ((fds[0].revents & POLLIN) != 0) {
        std::uint64_t ignored = 0;
        static_cast<void>(::read(wake_fd, &ignored, sizeof ignored));
      }
      if ((fds[1].revents & POLLIN) != 0) accept_all();
      // Only this thread adds or removes clients, so fds[2 + i] is still clients[i].
      const auto now = Clock::now();
      for (std::size_t i = 0; i + 2 < fds.size(); ++i) {
        Client& c = *clients[i];
        if ((fds[i + 2].revents & (POLLIN | POLLHUP | POLLERR)) != 0) read_from(c);
        if ((fds[i + 2].revents & POLLOUT) != 0) flush(c);
        if (c.session.state() == spnav::Session::State::handshake &&
            now - c.since > kHandshakeWait) {
          c.session.handshake_timed_out();
        }
      }
      std::erase_if(clients, [](const std::unique_ptr<Client>& c) {
        if (c->dead) ::close(c->fd);
        return c->dead;
      });
    }
  }

  void motion_to_all(const Vector6d& twist, std::int32_t period_ms) {
    for (const auto& c : clients) {
      if (!c->session.ready() || (c->session.event_mask() & spnav::kMaskMotion) == 0) continue;
      enqueue(*c, spnav::encode_motion(spnav::motion_counts(twist, linear_speed, angular_speed,
                                                            full_scale, c->session.sensitivity()),
                                       period_ms));
      flush(*c);
    }
  }

  void wake() const {
    const std::uint64_t one = 1;
    static_cast<void>(::write(wake_fd, &one, sizeof one));
  }
};

SpnavServer::SpnavServer(const SpnavSinkSettings& config, const LimitsSettings& limits)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.path = resolve_spnav_socket(config.socket);
  s.key = fmt::format("sinks.spnav.socket = {}", s.path);
  s.full_scale = config.full_scale;
  s.linear_speed = limits.linear_speed;
  s.angular_speed = limits.angular_speed;
  if (s.path.empty() || s.path.size() >= sizeof(sockaddr_un::sun_path)) {
    throw Error(fmt::format("{}: must be a path of 1 to {} bytes", s.key,
                            sizeof(sockaddr_un::sun_path) - 1));
  }
  if (config.full_scale <= 0 || !(limits.linear_speed > 0) || !(limits.angular_speed > 0)) {
    throw Error(fmt::format("sinks.spnav.full_scale = {}: full scale and limits must be > 0",
                            config.full_scale));
  }
  if (config.socket == "auto" && runtime_dir() == nullptr) {
    ensure_private_directory(fallback_dir(), "sinks.spnav.socket = auto");
  }
  const sockaddr_un addr = address_of(s.path);
  struct stat st {};
  if (::lstat(s.path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      throw Error(
          fmt::format("{}: exists and is not a socket; remove it or choose another path", s.key));
    }
    // A live server answers a connect; a stale file from a crashed run does not.
    const int probe = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    const bool live =
        probe >= 0 && ::connect(probe, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
    if (probe >= 0) ::close(probe);
    if (live) throw Failure(fmt::format("{}: another server is listening there", s.key));
    ::unlink(s.path.c_str());
  }
  s.listen_fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (s.listen_fd < 0)
    throw Failure(fmt::format("{}: cannot create a socket: {}", s.key, errno_text()));
  auto fail = [&](const char* what) {
    const std::string why = errno_text();
    ::close(s.listen_fd);
    throw Failure(fmt::format("{}: cannot {}: {}", s.key, what, why));
  };
  if (::bind(s.listen_fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) fail("bind");
  // Owner only, set before listen(): until then nobody can connect, whatever the umask gave.
  if (::chmod(s.path.c_str(), S_IRUSR | S_IWUSR) != 0) {
    ::unlink(s.path.c_str());
    fail("set permissions 0600");
  }
  if (::listen(s.listen_fd, 16) != 0) {
    ::unlink(s.path.c_str());
    fail("listen");
  }
  s.wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (s.wake_fd < 0) {
    ::unlink(s.path.c_str());
    fail("create an eventfd");
  }
  s.running = true;
  s.thread = std::thread([&s] { s.serve(); });
}

SpnavServer::~SpnavServer() { stop(); }

std::string SpnavServer::name() const { return "spnav:" + impl_->path; }

void SpnavServer::send(const TwistCommand& command) {
  Impl& s = *impl_;
  std::lock_guard lock(s.mutex);
  if (s.stopped) return;
  const Vector6d twist = command.valid ? command.twist : Vector6d::Zero();
  const auto counts = spnav::motion_counts(twist, s.linear_speed, s.angular_speed, s.full_scale);
  const bool zero =
      std::all_of(counts.begin(), counts.end(), [](std::int32_t v) { return v == 0; });
  if (!(zero && s.at_rest)) {
    double dt_ms = s.have_last_time ? (command.time_s - s.last_motion_time) * 1000.0 : 0.0;
    if (!std::isfinite(dt_ms)) dt_ms = 0;
    const auto period = static_cast<std::int32_t>(std::lround(std::clamp(dt_ms, 0.0, 1e6)));
    s.motion_to_all(zero ? Vector6d::Zero() : twist, period);
    s.last_motion_time = command.time_s;
    s.have_last_time = true;
  } else {
    for (const auto& c : s.clients) s.flush(*c);
  }
  s.at_rest = zero;
  s.wake();  // the thread drops clients marked dead and polls for writability
}

void SpnavServer::send_button(int button, bool pressed) {
  if (button < 0 || button >= spnav::kButtons) {
    throw Error(fmt::format("button = {}: must be in [0, {}]", button, spnav::kButtons - 1));
  }
  Impl& s = *impl_;
  std::lock_guard lock(s.mutex);
  if (s.stopped) return;
  for (const auto& c : s.clients) {
    if (!c->session.ready() || (c->session.event_mask() & spnav::kMaskButton) == 0) continue;
    s.enqueue(*c, spnav::encode_button(button, pressed));
    s.flush(*c);
  }
  s.wake();
}

void SpnavServer::stop() {
  Impl& s = *impl_;
  {
    std::lock_guard lock(s.mutex);
    if (s.stopped) return;
    s.stopped = true;
    s.motion_to_all(Vector6d::Zero(), 0);
  }
  s.running = false;
  s.wake();
  if (s.thread.joinable()) s.thread.join();
  std::lock_guard lock(s.mutex);
  for (const auto& c : s.clients) ::close(c->fd);
  s.clients.clear();
  ::close(s.listen_fd);
  ::close(s.wake_fd);
  ::unlink(s.path.c_str());
}

const std::string& SpnavServer::path() const { return impl_->path; }

std::size_t SpnavServer::clients() const {
  std::lock_guard lock(impl_->mutex);
  return static_cast<std::size_t>(std::count_if(impl_->clients.begin(), impl_->clients.end(),
                                                [](const auto& c) { return !c->dead; }));
}

std::uint64_t SpnavServer::accepted() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->accepted;
}

std::uint64_t SpnavServer::dropped() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->dropped;
}

}  // namespace markerservo
