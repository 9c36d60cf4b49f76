#include "markerservo/safety/enabling_device.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <libevdev/libevdev.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/control_loop.hpp"

namespace markerservo {

unsigned enable_key_code(const std::string& name) {
  const int code = libevdev_event_code_from_name(EV_KEY, name.c_str());
  if (code < 0) {
    throw Error(
        fmt::format("{}: not a key or button name of linux/input-event-codes.h (e.g. "
                    "BTN_TRIGGER, BTN_SOUTH, KEY_B; `evtest` shows a device's codes)",
                    name));
  }
  return static_cast<unsigned>(code);
}

std::string enable_key_name(unsigned code) {
  const char* name = libevdev_event_code_get_name(EV_KEY, code);
  return name != nullptr ? std::string(name) : fmt::format("key {}", code);
}

std::string_view to_string(EnableKeyState state) {
  switch (state) {
    case EnableKeyState::released:
      return "released";
    case EnableKeyState::held:
      return "held";
    case EnableKeyState::dropped:
      return "dropped";
    case EnableKeyState::failed:
      return "failed";
  }
  return "unknown";
}

void EnablingKey::feed(const input_event& e) {
  if (e.type == EV_SYN && e.code == SYN_DROPPED) {
    state_ = EnableKeyState::dropped;
    skipping_ = true;
    return;
  }
  if (skipping_) {
    if (e.type == EV_SYN && e.code == SYN_REPORT) skipping_ = false;
    return;
  }
  if (e.type != EV_KEY || e.code != code_) return;
  if (e.value == 1) {
    state_ = EnableKeyState::held;
  } else if (e.value == 0) {
    state_ = EnableKeyState::released;
  }
  // value 2, the auto-repeat of a key held down: never enables by itself.
}

void EnablingKey::fail() {
  state_ = EnableKeyState::failed;
  skipping_ = false;
}

/// One open device: a plain stream of records (dev == nullptr) or an evdev device.
struct EnablingDevice::Stream {
  int fd = -1;
  libevdev* dev = nullptr;
  std::vector<unsigned char> partial;  // a record cut by a short read of a plain stream

  void close() {
    if (dev != nullptr) {
      libevdev_grab(dev, LIBEVDEV_UNGRAB);
      libevdev_free(dev);
      dev = nullptr;
    }
    if (fd >= 0) ::close(fd);
    fd = -1;
    partial.clear();
  }
};

void EnablingDevice::StreamDeleter::operator()(Stream* s) const {
  s->close();
  delete s;
}

namespace {

/// Opens `path` as an evdev device with key `code`; false and `error` when it cannot.
bool open_evdev(const std::string& path, unsigned code, int& fd_out, libevdev*& dev_out, bool& down,
                std::string& error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    error = fmt::format("cannot open it: {}{}", std::strerror(e),
                        e == EACCES ? " (is the user in the group input?)" : "");
    return false;
  }
  libevdev* dev = nullptr;
  if (const int rc = libevdev_new_from_fd(fd, &dev); rc < 0) {
    error = fmt::format("not an evdev input device ({})", std::strerror(-rc));
    ::close(fd);
    return false;
  }
  if (libevdev_has_event_code(dev, EV_KEY, code) == 0) {
    error = fmt::format("\"{}\" has no key {}", libevdev_get_name(dev), enable_key_name(code));
    libevdev_free(dev);
    ::close(fd);
    return false;
  }
  if (const int rc = libevdev_grab(dev, LIBEVDEV_GRAB); rc < 0) {
    error = fmt::format("cannot grab it: {} (does another program hold it?)", std::strerror(-rc));
    libevdev_free(dev);
    ::close(fd);
    return false;
  }
  down = libevdev_get_event_value(dev, EV_KEY, code) != 0;
  fd_out = fd;
  dev_out = dev;
  return true;
}

}  // namespace

EnablingDevice::EnablingDevice(const std::string& path, unsigned code, ControlLoop& loop,
                               EnablingDeviceOptions options)
    : EnablingDevice(
          [this, path, code](Stream& s, std::string& error) {
            bool down = false;
            if (!open_evdev(path, code, s.fd, s.dev, down, error)) return false;
            const std::lock_guard lock(mutex_);
            status_.down_at_start = status_.down_at_start || (status_.reopens == 0 && down);
            return true;
          },
          path, code, loop, options) {}

EnablingDevice::EnablingDevice(std::function<int()> open, unsigned code, ControlLoop& loop,
                               EnablingDeviceOptions options)
    : EnablingDevice(
          [open = std::move(open)](Stream& s, std::string& error) {
            s.fd = open();
            if (s.fd < 0) {
              error = "the event stream is not available";
              return false;
            }
            ::fcntl(s.fd, F_SETFL, ::fcntl(s.fd, F_GETFL) | O_NONBLOCK);
            return true;
          },
          "an event stream", code, loop, options) {}

EnablingDevice::EnablingDevice(Opener open, std::string where, unsigned code, ControlLoop& loop,
                               EnablingDeviceOptions options)
    : open_(std::move(open)),
      where_(std::move(where)),
      key_(code),
      loop_(loop),
      options_(options),
      stream_(new Stream) {
  if (!(options_.renew_s > 0 && options_.lease_s > options_.renew_s && options_.reopen_s > 0)) {
    throw Error(fmt::format(
        "enabling device: lease_s = {}, renew_s = {}, reopen_s = {}: need 0 < renew_s < "
        "lease_s and reopen_s > 0",
        options_.lease_s, options_.renew_s, options_.reopen_s));
  }
  std::string error;
  if (!open_(*stream_, error)) {
    throw Failure(fmt::format("{}: {}", where_, error));
  }
  status_.open = true;
  if (::pipe2(wake_, O_CLOEXEC | O_NONBLOCK) != 0) {
    throw Failure(fmt::format("enabling device: cannot make a pipe: {}", std::strerror(errno)));
  }
  loop_.set_enabled(false);
  thread_ = std::thread([this] { run(); });
}

EnablingDevice::~EnablingDevice() {
  const char byte = 1;
  (void)!::write(wake_[1], &byte, 1);
  if (thread_.joinable()) thread_.join();
  loop_.set_enabled(false);
  ::close(wake_[0]);
  ::close(wake_[1]);
}

EnablingDeviceStatus EnablingDevice::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

std::string EnablingDevice::description() const {
  return fmt::format("{} on {}", enable_key_name(key_.code()), where_);
}

void EnablingDevice::fail(const std::string& error) {
  key_.fail();
  stream_->close();
  const std::lock_guard lock(mutex_);
  status_.open = false;
  ++status_.failures;
  status_.last_error = error;
}

void EnablingDevice::publish() {
  {
    const std::lock_guard lock(mutex_);
    status_.state = key_.state();
  }
  if (key_.held()) {
    loop_.set_enabled_until(loop_.now_s() + options_.lease_s);
  } else {
    loop_.set_enabled(false);
  }
}

bool EnablingDevice::read_available() {
  Stream& s = *stream_;
  const auto feed = [this](const input_event& e) {
    const bool was_held = key_.held();
    key_.feed(e);
    if (key_.held() && !was_held) {
      const std::lock_guard lock(mutex_);
      ++status_.presses;
    }
    // Publish at once on a release: the loop halts at its next period, not at the renewal.
    if (key_.held() != was_held) publish();
  };
  if (s.dev != nullptr) {
    for (;;) {
      input_event e{};
      int rc = libevdev_next_event(s.dev, LIBEVDEV_READ_FLAG_NORMAL, &e);
      if (rc == -EAGAIN) return true;
      if (rc == LIBEVDEV_READ_STATUS_SYNC) {
        // e is the SYN_DROPPED: halt. libevdev's re-synchronised deltas are not an observed
        // press, so they are read and dropped; the next press enables again.
        feed(e);
        do {
          rc = libevdev_next_event(s.dev, LIBEVDEV_READ_FLAG_SYNC, &e);
        } while (rc == LIBEVDEV_READ_STATUS_SYNC);
        input_event report{};
        report.type = EV_SYN;
        report.code = SYN_REPORT;
        feed(report);
        if (rc == -EAGAIN) return true;
      }
      if (rc < 0) {
        fail(fmt::format("read error: {}", std::strerror(-rc)));
        return false;
      }
      if (rc == LIBEVDEV_READ_STATUS_SUCCESS) feed(e);
    }
  }
  unsigned char buffer[64 * sizeof(input_event)];
  for (;;) {
    const ssize_t n = ::read(s.fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return true;
    if (n < 0) {
      fail(fmt::format("read error: {}", std::strerror(errno)));
      return false;
    }
    if (n == 0) {
      fail("end of the event stream");
      return false;
    }
    s.partial.insert(s.partial.end(), buffer, buffer + n);
    std::size_t used = 0;
    for (; used + sizeof(input_event) <= s.partial.size(); used += sizeof(input_event)) {
      input_event e{};
      std::memcpy(&e, s.partial.data() + used, sizeof e);
      feed(e);
    }
    s.partial.erase(s.partial.begin(), s.partial.begin() + static_cast<std::ptrdiff_t>(used));
  }
}

void EnablingDevice::run() {
  using Clock = std::chrono::steady_clock;
  const auto to_ms = [](double s) { return static_cast<int>(s * 1000.0 + 0.5); };
  auto next_reopen = Clock::now();
  for (;;) {
    if (stream_->fd < 0 && Clock::now() >= next_reopen) {
      std::string error;
      if (open_(*stream_, error)) {
        const std::lock_guard lock(mutex_);
        status_.open = true;
        ++status_.reopens;
      } else {
        next_reopen = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(options_.reopen_s));
      }
    }
    publish();
    pollfd fds[2] = {{wake_[0], POLLIN, 0}, {stream_->fd, POLLIN, 0}};
    const int timeout = key_.held()       ? to_ms(options_.renew_s)
                        : stream_->fd < 0 ? to_ms(options_.reopen_s)
                                          : -1;
    const int n = ::poll(fds, stream_->fd >= 0 ? 2 : 1, timeout);
    if (n < 0 && errno != EINTR) {
      fail(fmt::format("poll: {}", std::strerror(errno)));
      continue;
    }
    if (fds[0].revents != 0) break;
    if (stream_->fd >= 0 && fds[1].revents != 0) {
      // POLLHUP or POLLERR with nothing left to read shows as the end or an error of read().
      if (read_available() && (fds[1].revents & (POLLERR | POLLNVAL)) != 0) {
        fail("the device reported an error (unplugged?)");
      }
    }
  }
  key_.fail();
  stream_->close();
  loop_.set_enabled(false);
}

}  // namespace markerservo
