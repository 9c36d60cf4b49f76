#pragma once
// A sink that records what the control loop sends it, for the safety layer's tests.

#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include "markerservo/core/sink.hpp"

namespace markerservo::test {

/// Records every command with the steady-clock time it arrived, until it is stopped.
class RecordingSink : public Sink {
 public:
  using Clock = std::chrono::steady_clock;
  struct Entry {
    TwistCommand command;
    Clock::time_point received;
  };
  [[nodiscard]] std::string name() const override { return "recording"; }
  void send(const TwistCommand& command) override {
    const std::lock_guard lock(mutex_);
    if (stopped_) return;
    entries_.push_back({command, Clock::now()});
  }
  void stop() override {
    const std::lock_guard lock(mutex_);
    stopped_ = true;
    ++stop_calls_;
  }
  [[nodiscard]] std::vector<Entry> entries() const {
    const std::lock_guard lock(mutex_);
    return entries_;
  }
  [[nodiscard]] int stop_calls() const {
    const std::lock_guard lock(mutex_);
    return stop_calls_;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
  bool stopped_ = false;
  int stop_calls_ = 0;
};

}  // namespace markerservo::test
