#pragma once
// SIGINT and SIGTERM as an orderly stop for the commands that drive sinks.

#include <functional>
#include <thread>

namespace markerservo::cli {

/// While it lives, SIGINT and SIGTERM stop the command in order. The handler (sigaction) only
/// notes the signal and writes a byte into a pipe; a watcher thread then calls `on_signal`
/// at once, where it may take locks and talk to sinks (e.g. stop the control loop, which
/// sends its last zero and stops the sinks). The frame loop is expected to notice and end;
/// should it not have called frames_done() within `grace_s` [s] (a frame source blocked in
/// a read), the watcher ends the process with exit_code(). A second signal ends the process
/// at once (_exit, 128 + its number). The previous handlers come back in the destructor.
/// One object at a time per process.
class StopOnSignal {
 public:
  explicit StopOnSignal(std::function<void(int signal)> on_signal, double grace_s = 3.0);
  ~StopOnSignal();

  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;

  /// The frame loop has ended: no forced exit after a signal any more.
  void frames_done();

  /// The first signal received (SIGINT or SIGTERM), 0 before any.
  [[nodiscard]] int signal() const;

  /// The exit code the signal asks for: 130 for SIGINT, 143 for SIGTERM (128 + its number),
  /// 0 before any.
  [[nodiscard]] int exit_code() const;

 private:
  void watch();

  std::function<void(int)> on_signal_;
  double grace_s_;
  int pipe_[2] = {-1, -1};
  std::thread watcher_;
};

}  // namespace markerservo::cli
