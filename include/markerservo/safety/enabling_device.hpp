#pragma once

#include <linux/input.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

namespace markerservo {

class ControlLoop;

/// The code of a key or button named as in linux/input-event-codes.h, e.g. "BTN_TRIGGER" (a
/// gamepad or joystick button) or "KEY_B" (many USB foot pedals), resolved by libevdev.
/// Throws Error "NAME: not a key or button name ..." for anything else.
[[nodiscard]] unsigned enable_key_code(const std::string& name);

/// The name of a key or button code, e.g. "BTN_TRIGGER"; "key N" when it has none.
[[nodiscard]] std::string enable_key_name(unsigned code);

/// Where the hold-to-run logic of an enabling key stands.
enum class EnableKeyState {
  released,  ///< not held; also at the start whatever the key's state: only a press enables
  held,      ///< pressed, and no release, drop or failure since: motion allowed
  dropped,   ///< the kernel dropped events (SYN_DROPPED): halted until a fresh press
  failed,    ///< the device failed (read error, EOF, unplugged): halted until a fresh press
};

/// Short lower-case name of a state, e.g. "held".
[[nodiscard]] std::string_view to_string(EnableKeyState state);

/// The hold-to-run logic of one key, pure and clock-free (IEC 60204-1 9.2.5.8: motion only
/// while the enabling device is held). Fed the device's events in order:
/// - a press (EV_KEY, value 1) of the key enables; its release (value 0) halts;
/// - an auto-repeat (value 2) never enables: a key already down at the start, or down again
///   after a drop or failure, must be released and pressed afresh;
/// - SYN_DROPPED halts, and the events up to the next SYN_REPORT are ignored (the kernel's
///   rule: they are an incomplete picture); a press after it enables again;
/// - fail() halts; after the device is back, a press enables again.
class EnablingKey {
 public:
  /// For the key or button `code` (see enable_key_code).
  explicit EnablingKey(unsigned code) : code_(code) {}

  /// One event of the device, in the order the device gave them.
  void feed(const input_event& e);

  /// The device failed (read error, end of stream, unplugged): halts.
  void fail();

  /// True while motion is allowed.
  [[nodiscard]] bool held() const { return state_ == EnableKeyState::held; }

  [[nodiscard]] EnableKeyState state() const { return state_; }
  [[nodiscard]] unsigned code() const { return code_; }

 private:
  unsigned code_;
  EnableKeyState state_ = EnableKeyState::released;
  bool skipping_ = false;  // after SYN_DROPPED, until the next SYN_REPORT
};

/// Timing of an EnablingDevice.
struct EnablingDeviceOptions {
  double lease_s = 0.2;   ///< each renewal of a held key enables the loop this long [s]
  double renew_s = 0.05;  ///< renewal period while held [s], < lease_s
  double reopen_s = 0.5;  ///< retry period of a failed device [s]
};

/// What an EnablingDevice has seen so far.
struct EnablingDeviceStatus {
  EnableKeyState state = EnableKeyState::released;
  bool open = false;           ///< the device is open (not failed and waiting to reopen)
  bool down_at_start = false;  ///< an evdev device reported the key down when opened
  std::uint64_t presses = 0;   ///< presses of the key seen
  std::uint64_t failures = 0;  ///< read errors, ends of stream and unplugs
  std::uint64_t reopens = 0;   ///< times the device came back after a failure
  std::string last_error;      ///< what the last failure was, empty before any
};

/// An enabling device (a foot pedal, a gamepad's button, any evdev key) driving the control
/// loop's dead-man. Its own thread reads the device's events (EnablingKey's logic) and, while
/// the key is held, renews a lease of the loop (ControlLoop::set_enabled_until) every
/// options.renew_s for options.lease_s; a release, drop or failure revokes it at once, so the
/// loop halts at its next period. Should this thread stall, the lease runs out by itself.
/// After a failure the device is reopened every options.reopen_s; it enables again only on a
/// fresh press. The loop must outlive the device.
class EnablingDevice {
 public:
  /// Opens the evdev device at `path` (e.g. /dev/input/by-id/usb-...-event-kbd) through
  /// libevdev and grabs it, so its key reaches no other program. Throws Failure beginning
  /// with the path ("PATH: cannot open it: ...") when it cannot be opened, is not an evdev
  /// device, has no key `code`, or another program has grabbed it.
  EnablingDevice(const std::string& path, unsigned code, ControlLoop& loop,
                 EnablingDeviceOptions options = {});

  /// Reads plain struct input_event records from the file descriptors `open` returns (a
  /// pipe, a socket, a FIFO: any stream, no evdev ioctl needed), at the start and again after
  /// each failure; `open` returns -1 while the stream is not available. This object owns
  /// and closes the descriptors. Throws Error when the first call returns -1.
  EnablingDevice(std::function<int()> open, unsigned code, ControlLoop& loop,
                 EnablingDeviceOptions options = {});

  /// Revokes the lease and ends the thread.
  ~EnablingDevice();

  EnablingDevice(const EnablingDevice&) = delete;
  EnablingDevice& operator=(const EnablingDevice&) = delete;

  /// A copy of the status, from any thread.
  [[nodiscard]] EnablingDeviceStatus status() const;

  /// "BTN_TRIGGER on /dev/input/event5" or "KEY_B on an event stream".
  [[nodiscard]] std::string description() const;

 private:
  struct Stream;
  using Opener = std::function<bool(Stream&, std::string& error)>;
  EnablingDevice(Opener open, std::string where, unsigned code, ControlLoop& loop,
                 EnablingDeviceOptions options);
  void run();
  bool read_available();
  void fail(const std::string& error);
  void publish();

  Opener open_;
  std::string where_;
  EnablingKey key_;
  ControlLoop& loop_;
  EnablingDeviceOptions options_;
  struct StreamDeleter {
    void operator()(Stream* s) const;
  };
  std::unique_ptr<Stream, StreamDeleter> stream_;
  int wake_[2] = {-1, -1};

  mutable std::mutex mutex_;
  EnablingDeviceStatus status_;
  std::thread thread_;
};

}  // namespace markerservo
