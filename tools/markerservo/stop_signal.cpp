#include "stop_signal.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "markerservo/core/error.hpp"

namespace markerservo::cli {
namespace {

// What the handler may touch: lock-free atomics and write(2).
std::atomic<int> g_signal{0};
std::atomic<int> g_pipe{-1};
struct sigaction g_old_int {
}, g_old_term{};

constexpr unsigned char kQuit = 0;     // the destructor: end the watcher
constexpr unsigned char kDone = 0xff;  // frames_done()

extern "C" void on_stop_signal(int sig) {
  int none = 0;
  if (!g_signal.compare_exchange_strong(none, sig)) {
    static const char message[] = "markerservo: second signal: ending at once\n";
    (void)!::write(STDERR_FILENO, message, sizeof message - 1);
    ::_exit(128 + sig);
  }
  const unsigned char byte = static_cast<unsigned char>(sig);
  (void)!::write(g_pipe.load(), &byte, 1);
}

/// One byte from `fd`, waiting at most `timeout_ms` (-1: for ever); -1 on a timeout.
int read_byte(int fd, int timeout_ms) {
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const int n = ::poll(&p, 1, timeout_ms);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return -1;
    unsigned char byte = 0;
    const ssize_t r = ::read(fd, &byte, 1);
    if (r < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (r <= 0) return kQuit;
    return byte;
  }
}

}  // namespace

StopOnSignal::StopOnSignal(std::function<void(int)> on_signal, double grace_s)
    : on_signal_(std::move(on_signal)), grace_s_(grace_s) {
  if (::pipe2(pipe_, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw Error(fmt::format("signals: cannot make a pipe: {}", std::strerror(errno)));
  }
  g_signal.store(0);
  g_pipe.store(pipe_[1]);
  watcher_ = std::thread([this] { watch(); });
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &action, &g_old_int);
  ::sigaction(SIGTERM, &action, &g_old_term);
}

StopOnSignal::~StopOnSignal() {
  ::sigaction(SIGINT, &g_old_int, nullptr);
  ::sigaction(SIGTERM, &g_old_term, nullptr);
  const unsigned char byte = kQuit;
  (void)!::write(pipe_[1], &byte, 1);
  if (watcher_.joinable()) watcher_.join();
  g_pipe.store(-1);
  ::close(pipe_[0]);
  ::close(pipe_[1]);
}

void StopOnSignal::frames_done() {
  const unsigned char byte = kDone;
  (void)!::write(pipe_[1], &byte, 1);
}

int StopOnSignal::signal() const { return g_signal.load(); }

int StopOnSignal::exit_code() const {
  const int s = g_signal.load();
  return s == 0 ? 0 : 128 + s;
}

void StopOnSignal::watch() {
  bool done = false;
  for (;;) {
    const int byte = read_byte(pipe_[0], -1);
    if (byte == kQuit) return;
    if (byte == kDone) {
      done = true;
      continue;
    }
    on_signal_(byte);
    while (!done) {
      const int next = read_byte(pipe_[0], static_cast<int>(grace_s_ * 1000));
      if (next == kQuit) return;
      if (next == kDone) {
        done = true;
      } else if (next < 0) {
        fmt::print(stderr,
                   "markerservo: the frame source did not return within {} s of the signal; "
                   "ending now (the sinks were stopped)\n",
                   grace_s_);
        std::fflush(stdout);
        ::_exit(128 + byte);
      }
    }
  }
}

}  // namespace markerservo::cli
