#pragma once

#include <stdexcept>
#include <string>

namespace markerservo {

/// Whose side an Error is on; the command-line program turns it into its exit code.
enum class ErrorKind {
  /// What was asked is wrong: a configuration value or an option out of its range, a name
  /// that is not known, an input (config, video, CSV) that is missing or not what it should
  /// be. Fixed by changing the request; the program exits with 2.
  usage,
  /// What was asked is right but doing it failed: a file or folder that cannot be written,
  /// a camera, enabling device or display that fails, a socket that cannot be opened or a
  /// connection that is lost. The program exits with 1.
  failure,
};

/// The one exception type of the project: a broken contract, a bad configuration or a failed
/// operation. The message names the key or the value the library knows (the file, the
/// device path), the bad value and what is allowed, e.g. "servo.gain = -1: must be > 0";
/// it never names a command-line flag (the program adds that). Expected per-frame outcomes
/// are values, never this.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what, ErrorKind kind = ErrorKind::usage)
      : std::runtime_error(what), kind_(kind) {}

  /// Usage (the request is wrong) or failure (carrying it out failed).
  ErrorKind kind() const noexcept { return kind_; }

 private:
  ErrorKind kind_;
};

/// An Error of kind failure: the request was right, carrying it out failed
/// ("out/run.csv: cannot write this file").
class Failure : public Error {
 public:
  explicit Failure(const std::string& what) : Error(what, ErrorKind::failure) {}
};

}  // namespace markerservo
