#include "progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <utility>

namespace markerservo::cli {

ProgressLine::ProgressLine(std::string name, std::optional<int> total, std::string unit)
    : name_(std::move(name)),
      total_(total),
      unit_(std::move(unit)),
      tty_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()) {}

void ProgressLine::update(int done) {
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const bool last = total_ && done >= *total_;
  if (tty_) {
    // A redraw at most every 0.1 s: the detector runs thousands of frames a second.
    if (elapsed - last_print_ < 0.1 && !last) return;
    last_print_ = elapsed;
    if (total_) {
      const double left = done > 0 ? elapsed * (*total_ - done) / done : 0.0;
      fmt::print(stderr, "\r{}: {}/{} {} ({:3d} %), {:.1f} s elapsed, {:.1f} s left ", name_, done,
                 *total_, unit_, 100 * done / std::max(1, *total_), elapsed, left);
    } else {
      fmt::print(stderr, "\r{}: {} {}, {:.1f} s elapsed ", name_, done, unit_, elapsed);
    }
    return;
  }
  const int step = total_ ? 10 * done / std::max(1, *total_) : done / 500;
  if (step == last_step_) return;
  last_step_ = step;
  if (total_) {
    fmt::print(stderr, "{}: {}/{} {} ({} %)\n", name_, done, *total_, unit_,
               100 * done / std::max(1, *total_));
  } else {
    fmt::print(stderr, "{}: {} {}\n", name_, done, unit_);
  }
}

void ProgressLine::finish() {
  if (tty_ && last_print_ >= 0) fmt::print(stderr, "\n");
}

}  // namespace markerservo::cli
