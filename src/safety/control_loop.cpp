#include "markerservo/safety/control_loop.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

double checked_period(double rate_hz) {
  if (!std::isfinite(rate_hz) || rate_hz <= 0 || rate_hz > 1000) {
    throw Error(fmt::format("rate_hz = {}: must be a number in (0, 1000]", rate_hz));
  }
  return 1.0 / rate_hz;
}

constexpr std::size_t kMaxSinkErrors = 100;

}  // namespace

struct ControlLoop::Lane {
  explicit Lane(Sink& s) : sink(s) {}
  Sink& sink;
  std::mutex mutex;  // guards everything below
  std::condition_variable wake;
  std::optional<TwistCommand> pending;
  // The capture time [s, loop clock] of the frame whose first command `pending` carries, or
  // one it superseded from the same frame.
  std::optional<double> pending_frame_s;
  bool closing = false;
  std::uint64_t slow = 0;
  double worst_s = 0;
  std::uint64_t superseded = 0;
  LatencyStats to_sent;
  std::uint64_t frames_superseded = 0;
  std::thread thread;
};

ControlLoop::ControlLoop(const LimitsSettings& limits,
                         std::vector<std::reference_wrapper<Sink>> sinks, double rate_hz,
                         LoopClock clock)
    : sinks_(std::move(sinks)),
      period_s_(checked_period(rate_hz)),
      epoch_(Clock::now()),
      clock_(clock),
      filter_(limits, period_s_) {
  if (clock_ == LoopClock::simulated) return;  // no threads: submit() sends
  for (Sink& sink : sinks_) {
    lanes_.push_back(std::make_unique<Lane>(sink));
    Lane& lane = *lanes_.back();
    lane.thread = std::thread([this, &lane] { serve(lane); });
  }
  thread_ = std::thread([this] { run(); });
}

ControlLoop::~ControlLoop() { stop(); }

double ControlLoop::to_loop_time(Clock::time_point t) const {
  return std::chrono::duration<double>(t - epoch_).count();
}

double ControlLoop::now_s() const {
  if (clock_ == LoopClock::simulated) {
    const std::lock_guard lock(mutex_);
    return simulated_now_s_;
  }
  return to_loop_time(Clock::now());
}

void ControlLoop::run_simulated_until(double time_s) {
  // Tick times from their index, as SimRobotChain does: a sum of periods would drift.
  std::unique_lock lock(mutex_);
  while (!stopping_ &&
         static_cast<double>(simulated_ticks_) * period_s_ < time_s - 1e-9 * period_s_) {
    const TwistCommand command = filter_.step(static_cast<double>(simulated_ticks_) * period_s_);
    ++simulated_ticks_;
    last_ = command;
    lock.unlock();
    send_to_all(command);
    lock.lock();
  }
  simulated_now_s_ = std::max(simulated_now_s_, time_s);
}

void ControlLoop::submit(const std::optional<Vector6d>& twist, Clock::time_point captured) {
  submit(twist, to_loop_time(captured));
}

void ControlLoop::submit(const std::optional<Vector6d>& twist, double frame_time_s) {
  if (clock_ == LoopClock::simulated) {
    if (!std::isfinite(frame_time_s) || frame_time_s < now_s()) {
      throw Error(
          fmt::format("frame_time_s = {}: must be finite and not before the last frame ({})",
                      frame_time_s, now_s()));
    }
    run_simulated_until(frame_time_s);
    const std::lock_guard lock(mutex_);
    if (!stopping_) filter_.submit(twist, frame_time_s, frame_time_s);
    return;
  }
  const std::lock_guard lock(mutex_);
  if (stopping_) return;
  // The time is read under the lock, so a tick never sees a submission from its future.
  const double now = now_s();
  filter_.submit(twist, frame_time_s, now);
  if (unused_frame_s_) ++frames_superseded_;
  unused_frame_s_.reset();
  // A frame time the filter calls invalid (not finite, after its submission) is not measured.
  if (std::isfinite(frame_time_s) && frame_time_s <= now) {
    unused_frame_s_ = frame_time_s;
    unused_submit_s_ = now;
  }
}

void ControlLoop::set_enabled(bool enabled) {
  const std::lock_guard lock(mutex_);
  filter_.set_enabled(enabled);
}

void ControlLoop::set_enabled_until(double until_s) {
  const std::lock_guard lock(mutex_);
  filter_.set_enabled_until(until_s);
}

TwistCommand ControlLoop::last_command() const {
  const std::lock_guard lock(mutex_);
  return last_;
}

HaltReason ControlLoop::halt_reason() const {
  const std::lock_guard lock(mutex_);
  return filter_.halt_reason();
}

std::vector<std::string> ControlLoop::sink_errors() const {
  const std::lock_guard lock(mutex_);
  return sink_errors_;
}

std::vector<SlowSends> ControlLoop::slow_sends() const {
  std::vector<SlowSends> slow;
  for (const auto& lane : lanes_) {
    const std::lock_guard lock(lane->mutex);
    if (lane->slow == 0) continue;
    slow.push_back({lane->sink.name(), lane->slow, lane->worst_s, lane->superseded});
  }
  return slow;
}

LoopLatency ControlLoop::latency() const {
  LoopLatency r;
  std::optional<LatencyStats> to_command;
  std::optional<LatencyStats> submit_to_command;
  {
    // Copies under the lock, sorted outside it: the ticks must not wait for a sort.
    const std::lock_guard lock(mutex_);
    to_command = to_command_;
    submit_to_command = submit_to_command_;
    r.superseded = frames_superseded_ + (stopping_ && unused_frame_s_ ? 1 : 0);
  }
  r.to_command = to_command->summary();
  r.submit_to_command = submit_to_command->summary();
  for (const auto& lane : lanes_) {
    std::optional<LatencyStats> to_sent;
    std::uint64_t superseded = 0;
    {
      const std::lock_guard lock(lane->mutex);
      to_sent = lane->to_sent;
      superseded = lane->frames_superseded;
    }
    r.sinks.push_back({lane->sink.name(), to_sent->summary(), superseded});
  }
  return r;
}

double ControlLoop::recent_latency_ms() const {
  const std::lock_guard lock(mutex_);
  return to_command_.recent_median_ms();
}

void ControlLoop::send_to_all(const TwistCommand& command, std::optional<double> frame_s) {
  if (clock_ == LoopClock::simulated) {
    // On the caller's thread, every command: the simulated arm integrates each one.
    for (Sink& sink : sinks_) {
      try {
        sink.send(command);
      } catch (const std::exception& e) {
        const std::lock_guard lock(mutex_);
        if (sink_errors_.size() < kMaxSinkErrors) {
          sink_errors_.push_back(fmt::format("{}: {}", sink.name(), e.what()));
        }
      }
    }
    return;
  }
  for (const auto& lane : lanes_) {
    {
      const std::lock_guard lock(lane->mutex);
      // Latest wins: a velocity command that waited behind a newer one is stale.
      if (lane->pending) ++lane->superseded;
      lane->pending = command;
      // A command without a frame of its own comes from the frame of the one it replaces.
      if (frame_s) {
        if (lane->pending_frame_s) ++lane->frames_superseded;
        lane->pending_frame_s = frame_s;
      }
    }
    lane->wake.notify_one();
  }
}

void ControlLoop::serve(Lane& lane) {
  std::unique_lock lock(lane.mutex);
  while (true) {
    lane.wake.wait(lock, [&] { return lane.pending.has_value() || lane.closing; });
    if (!lane.pending) return;  // closing, and the last command was delivered
    const TwistCommand command = *lane.pending;
    const std::optional<double> frame_s = lane.pending_frame_s;
    lane.pending.reset();
    lane.pending_frame_s.reset();
    lock.unlock();
    const auto start = Clock::now();
    try {
      lane.sink.send(command);
    } catch (const std::exception& e) {
      const std::lock_guard errors_lock(mutex_);
      // A sink that fails every period must not fill the memory.
      if (sink_errors_.size() < kMaxSinkErrors) {
        sink_errors_.push_back(fmt::format("{}: {}", lane.sink.name(), e.what()));
      }
    }
    const auto end = Clock::now();
    const double took_s = std::chrono::duration<double>(end - start).count();
    lock.lock();
    if (took_s > kSlowSendFraction * period_s_) ++lane.slow;
    lane.worst_s = std::max(lane.worst_s, took_s);
    if (frame_s) lane.to_sent.add(1000 * std::max(0.0, to_loop_time(end) - *frame_s));
  }
}

void ControlLoop::run() {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s_));
  auto next = Clock::now();
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    if (wake_.wait_until(lock, next, [this] { return stopping_; })) break;
    const double tick_s = now_s();
    const TwistCommand command = filter_.step(tick_s);
    last_ = command;
    // The first command computed from the latest frame's twist: that frame's latency.
    const std::optional<double> frame_s = unused_frame_s_;
    if (frame_s) {
      to_command_.add(1000 * (tick_s - *frame_s));
      submit_to_command_.add(1000 * (tick_s - unused_submit_s_));
      unused_frame_s_.reset();
    }
    lock.unlock();
    send_to_all(command, frame_s);
    lock.lock();
    next += period;
    // Behind schedule (a busy machine): tick now, but do not burst to catch up.
    const auto now = Clock::now();
    if (next < now) next = now;
  }
}

void ControlLoop::stop() {
  const std::lock_guard stop_lock(stop_mutex_);
  if (stopped_) return;
  stopped_ = true;
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  TwistCommand last;
  {
    const std::lock_guard lock(mutex_);
    filter_.set_enabled(false);
    last = filter_.step(clock_ == LoopClock::simulated ? simulated_now_s_ : now_s());
    last_ = last;
  }
  send_to_all(last);
  for (const auto& lane : lanes_) {
    {
      const std::lock_guard lock(lane->mutex);
      lane->closing = true;
    }
    lane->wake.notify_one();
    if (lane->thread.joinable()) lane->thread.join();
  }
  for (Sink& sink : sinks_) {
    try {
      sink.stop();
    } catch (const std::exception& e) {
      const std::lock_guard lock(mutex_);
      sink_errors_.push_back(fmt::format("{}: {}", sink.name(), e.what()));
    }
  }
}

}  // namespace markerservo
