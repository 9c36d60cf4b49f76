#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "markerservo/core/pose.hpp"
#include "markerservo/core/sink.hpp"
#include "markerservo/safety/latency_stats.hpp"
#include "markerservo/safety/limits_settings.hpp"
#include "markerservo/safety/safety_filter.hpp"

namespace markerservo {

/// A sink whose send() took longer than ControlLoop::kSlowSendFraction of the period.
struct SlowSends {
  std::string sink;              ///< the sink's name()
  std::uint64_t count = 0;       ///< send() calls longer than the fraction of the period
  double worst_s = 0;            ///< the longest send() [s]
  std::uint64_t superseded = 0;  ///< commands replaced by a newer one before the sink took them
};

/// One sink's latencies: from a frame's capture to the return of the send() that delivered
/// the first command computed from that frame's twist (or a later one of the same frame, when
/// the sink was busy and that one superseded it).
struct SinkLatency {
  std::string sink;              ///< the sink's name()
  LatencySummary to_sent;        ///< capture -> this sink's send() returned [ms]
  std::uint64_t superseded = 0;  ///< frames whose commands a newer frame's replaced in this sink
};

/// The latencies a ControlLoop measured (LoopClock::steady only; the scene's clock has none).
/// Each submitted frame is measured at the first tick after its submission, whose command is
/// the first computed from the frame's twist (moving or halted).
struct LoopLatency {
  LatencySummary to_command;         ///< capture -> the command out of the SafetyFilter [ms]
  LatencySummary submit_to_command;  ///< submit() -> that command: the wait for the tick [ms]
  std::uint64_t superseded = 0;      ///< frames no tick used: a newer one came first, or stop()
  std::vector<SinkLatency> sinks;    ///< capture -> each sink's send() returned, sink order
};

/// The control loop: its own thread ticks at a fixed rate, runs the SafetyFilter on the
/// latest submitted twist and sends the result to every sink, one command per period, also
/// when halted. Because the ticking does not depend on the producer (the camera and the
/// pipeline), a producer that hangs completely still gets the robot halted by the watchdog
/// within limits.watchdog_ms plus one period (plus the scheduler's latency).
///
/// Each sink's send() runs on a thread of its own, so a slow sink cannot hold up the ticks
/// or the other sinks: the loop hands each sink the newest command, and a sink still busy
/// with an older one takes the newest when it is free (the ones in between are superseded,
/// never delivered late). Every sink sees increasing sequence numbers and, after a halt, a
/// zero command as soon as it is free. Sends longer than kSlowSendFraction of the period
/// are counted (slow_sends()).
///
/// It measures, for every submitted frame, the time from the frame's capture to the first
/// command computed from its twist and to each sink's send() of it returning (latency()).
/// The measurement reads the clock the loop reads anyway and records in O(1); it changes
/// neither what is sent nor when.
///
/// The threads start in the constructor and end in stop() or the destructor. submit(),
/// set_enabled() and the accessors may be called from any thread. The sinks must outlive
/// the loop; each one's send() is called from one thread at a time, never concurrently.
///
/// With LoopClock::simulated there are no threads: the loop keeps the time of the frames it
/// is given (a synthetic scene's own clock), and each submit() first runs the control periods
/// that start before the frame's time, sending every command to every sink on the caller's
/// thread (none superseded). A source slower than real time then slows the robot's time with
/// it, instead of stalling the watchdog between frames; it is for the simulated arm, which
/// has no clock of its own.
class ControlLoop {
 public:
  using Clock = std::chrono::steady_clock;

  /// A send() longer than this fraction of the period is slow (counted in slow_sends()).
  static constexpr double kSlowSendFraction = 0.25;

  /// Where the loop's time comes from.
  enum class LoopClock {
    steady,     ///< its own thread ticks on the steady clock (cameras, video files)
    simulated,  ///< the frames' times drive the ticks (a scene rendered on the fly)
  };

  /// Starts ticking at `rate_hz` [Hz] (in (0, 1000]) with `limits`; throws Error for a bad
  /// rate ("rate_hz = 0: must be a number in (0, 1000]") or bad limits (see SafetyFilter).
  ControlLoop(const LimitsSettings& limits, std::vector<std::reference_wrapper<Sink>> sinks,
              double rate_hz = 100.0, LoopClock clock = LoopClock::steady);

  /// Stops the loop as stop() does.
  ~ControlLoop();

  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// The latest control-law output (robot base frame, m/s and rad/s; nullopt = controller not
  /// seen) and the capture time of its frame on this loop's clock [s] (see now_s()). With
  /// LoopClock::simulated, first runs the periods that start before frame_time_s, which then
  /// becomes now_s(); frames must come in time order.
  void submit(const std::optional<Vector6d>& twist, double frame_time_s);

  /// The same with the frame's capture time on the steady clock, e.g. a FrameSource's
  /// capture_time(); the watchdog judges the frame's age from it.
  void submit(const std::optional<Vector6d>& twist, Clock::time_point captured);

  /// The dead-man input: motion only while enabled. Starts disabled.
  void set_enabled(bool enabled);

  /// The dead-man as a lease: motion only at ticks before `until_s` [s, on now_s()'s clock];
  /// the loop's own thread judges it at every tick (SafetyFilter::set_enabled_until), so a
  /// producer that hangs cannot extend it.
  void set_enabled_until(double until_s);

  /// Seconds since the loop was constructed, on the steady clock, or with LoopClock::simulated
  /// the last frame's time: the clock of frame times and of TwistCommand::time_s [s].
  [[nodiscard]] double now_s() const;

  /// The same clock for a time point taken elsewhere, e.g. a frame's capture time [s].
  [[nodiscard]] double to_loop_time(Clock::time_point t) const;

  /// The last command sent to the sinks (sequence 0, invalid, before the first tick).
  [[nodiscard]] TwistCommand last_command() const;

  /// Why the last command halted, HaltReason::none when it moved.
  [[nodiscard]] HaltReason halt_reason() const;

  /// The control period [s].
  [[nodiscard]] double period_s() const { return period_s_; }

  /// Messages of exceptions thrown by sinks' send() or stop() (which must not throw), the
  /// first 100; the loop caught them and went on serving the other sinks.
  [[nodiscard]] std::vector<std::string> sink_errors() const;

  /// The sinks with slow send() calls so far, in the order of the sinks (none: empty).
  [[nodiscard]] std::vector<SlowSends> slow_sends() const;

  /// The latencies measured so far (see LoopLatency); sorts copies of the samples, so it is
  /// for the end of a run, not for every frame (recent_latency_ms() is).
  [[nodiscard]] LoopLatency latency() const;

  /// Median of the last LatencyStats::kRecent frames' capture -> command [ms]; NaN before
  /// the first measured frame and with LoopClock::simulated.
  [[nodiscard]] double recent_latency_ms() const;

  /// Ends the thread, sends a last zero command (valid false) to every sink, waits until
  /// each took it and calls their stop(). Idempotent; submit() afterwards has no effect.
  void stop();

 private:
  struct Lane;  // one sink, its newest command and its thread

  void run();
  void send_to_all(const TwistCommand& command, std::optional<double> frame_s = std::nullopt);
  void serve(Lane& lane);
  void run_simulated_until(double time_s);

  std::vector<std::reference_wrapper<Sink>> sinks_;
  std::vector<std::unique_ptr<Lane>> lanes_;
  double period_s_;
  Clock::time_point epoch_;
  LoopClock clock_;
  double simulated_now_s_ = 0;        ///< LoopClock::simulated: the latest frame time [s]
  std::int64_t simulated_ticks_ = 0;  ///< periods run; the next starts at ticks * period [s]

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  SafetyFilter filter_;
  TwistCommand last_;
  std::vector<std::string> sink_errors_;
  bool stopping_ = false;
  // The latest frame no tick has used yet: its capture and submission times [s, loop clock].
  std::optional<double> unused_frame_s_;
  double unused_submit_s_ = 0;
  LatencyStats to_command_;
  LatencyStats submit_to_command_;
  std::uint64_t frames_superseded_ = 0;

  std::mutex stop_mutex_;
  bool stopped_ = false;
  std::thread thread_;
};

}  // namespace markerservo
