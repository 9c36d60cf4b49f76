#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace markerservo::cli {

/// Progress of a long job on stderr: on a terminal one line redrawn at most ten times a
/// second, with the time spent and, when the total is known, the time left; otherwise a
/// line per tenth of the job (per 500 items when the total is unknown).
class ProgressLine {
 public:
  /// `unit` names the items ("frames", "trials").
  ProgressLine(std::string name, std::optional<int> total, std::string unit = "frames");

  /// `done` items of the total are finished.
  void update(int done);

  /// Ends the redrawn line, if there is one.
  void finish();

 private:
  std::string name_;
  std::optional<int> total_;
  std::string unit_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  double last_print_ = -1;
  int last_step_ = -1;
};

}  // namespace markerservo::cli
