#pragma once

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "markerservo/config/config.hpp"
#include "markerservo/core/camera_calibration.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/safety/latency_stats.hpp"
#include "markerservo/source/frame_source.hpp"
#include "markerservo/source/stream_source.hpp"
#include "markerservo/synth/synth_source.hpp"

namespace markerservo::cli {

/// "median 41.2 ms, p95 52.0 ms, max 77.3 ms over 1800 frames" (with ", a uniform sample of
/// them" when the record held a sample), or "no frame measured".
std::string latency_text(const LatencySummary& s);

/// A flag and the value it was given (a path, a name), which the library's messages about
/// that value begin with, bare or in quotes.
struct FlagOf {
  std::string_view flag;  ///< "--input"
  std::string value;      ///< "clip.avi"
};

/// `error` of the same kind with `flag.flag` in front, when its message begins with
/// `flag.value` ("clip.avi: cannot open this video" -> "--input = clip.avi: cannot open this
/// video"); nullopt when it begins with something else or the value is empty.
std::optional<Error> with_flag(const FlagOf& flag, const Error& error);

/// A flag and the library's key for the option it sets: "--accurate-px" for
/// EvalOptions::accurate_px.
struct FlagKey {
  std::string_view flag;  ///< "--accurate-px"
  std::string_view key;   ///< "accurate_px"
};

/// `error` of the same kind with every whole-word `key` in its message replaced by its flag:
/// "wrong_px = 3: must be in [accurate_px = 5, 10000) px" -> "--wrong-px = 3: must be in
/// [--accurate-px = 5, 10000) px".
Error with_flags(std::initializer_list<FlagKey> keys, const Error& error);

/// Runs `body` and returns what it returns; an Error it throws is thrown again through
/// with_flags(keys, ...).
template <class Body>
decltype(auto) for_keys(std::initializer_list<FlagKey> keys, Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const Error& e) {
    throw with_flags(keys, e);
  }
}

/// Runs `body` and returns what it returns; an Error it throws is thrown again, of the same
/// kind, with the flag in front: as with_flag when the message begins with `value`, else
/// "--config = a.yaml: camera.width = -5: ..." ("--flag: ..." for an empty value).
template <class Body>
decltype(auto) for_flag(std::string_view flag, const std::string& value, Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const Error& e) {
    if (std::optional<Error> named = with_flag({flag, value}, e)) throw *named;
    throw Error(value.empty() ? fmt::format("{}: {}", flag, e.what())
                              : fmt::format("{} = {}: {}", flag, value, e.what()),
                e.kind());
  }
}

/// Runs `body` and returns what it returns; an Error it throws is thrown again with the
/// first of `flags` whose head its message begins with (with_flag), or unchanged when none.
/// For a library call that takes several options at once ("--truth", "--images", ...).
template <class Body>
decltype(auto) for_flags(std::initializer_list<FlagOf> flags, Body&& body) {
  try {
    return std::forward<Body>(body)();
  } catch (const Error& e) {
    for (const FlagOf& flag : flags) {
      if (std::optional<Error> named = with_flag(flag, e)) throw *named;
    }
    throw;
  }
}

/// Opens the window `name` (open_window_or_throw); without a display the Error says what
/// to do: "no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use --headless".
void open_window_or_headless(const std::string& name);

/// Opens --input = `input` for the command `name` (open_input): a network stream's reports
/// (drops, reconnection attempts) are printed on stderr, each line beginning with `name`; an
/// Error names --input, the password of a stream's URL hidden.
std::unique_ptr<FrameSource> open_input_for(const std::string& name, const std::string& input,
                                            const Config& config, CaptureOptions capture);

/// The config named by --config, or the built-in default when the path is empty; an Error
/// in the file names --config and the file.
Config config_or_default(const std::string& path);

/// Options shared by the subcommands that read a config.
struct ConfigOption {
  std::string path;  ///< --config; empty means the built-in default
};

/// The size of a calibration target on the command line (calibrate-camera, synth, board).
struct TargetArgs {
  std::string pattern = "chessboard";  ///< --pattern
  int rows = 6;                        ///< --rows: points down the target
  int columns = 9;                     ///< --columns: points along a row
  double square_mm = 18;              ///< --square-mm: square side or dot pitch [mm]; 9 x 6 fits A4
  std::string dictionary = "4x4_50";  ///< --dictionary: ChArUco's codes
  double marker_ratio = 0.7;          ///< --marker-ratio: ChArUco's code side over the square's
};

/// Registers --rows, --columns, --square-mm, --dictionary and --marker-ratio on `sub`.
void add_target_size_options(CLI::App* sub, TargetArgs& args);

/// Registers --pattern (chessboard, circles, asymmetric_circles) and the size options.
void add_target_options(CLI::App* sub, TargetArgs& args);

/// The target the options name; an Error names the flag.
CalibrationTarget target_of(const TargetArgs& args);

/// "chessboard of 9 x 6 inner corners, 25 mm squares", for messages.
std::string describe_target(const CalibrationTarget& target);

/// Makes `option` accept only an integer in [lo, hi]; anything else is bad usage, thrown
/// while parsing as Error "--frames = -5: must be an integer >= 0" (or "in [1, 8]").
CLI::Option* require_integer(CLI::Option* option, long long lo,
                             long long hi = std::numeric_limits<long long>::max());

/// Makes `option` accept only a number in [lo, hi] (in (lo, hi] when `lo_open`); anything
/// else is bad usage, thrown while parsing as Error "--fps = 0: must be a number > 0".
CLI::Option* require_number(CLI::Option* option, double lo,
                            double hi = std::numeric_limits<double>::infinity(),
                            bool lo_open = false);

/// Creates the folder `path` when missing and checks that a file can be written into it, so
/// that a command fails before its work rather than after it; throws Failure naming `option`
/// ("--report = out/r: cannot write into this folder (Not a directory)").
void check_writable_folder(const std::string& option, const std::filesystem::path& path);

/// Checks that the file `path` can be written, leaving an existing one as it is; throws
/// Failure naming `option` ("--json = /x/e.json: cannot write this file").
void check_writable_file(const std::string& option, const std::filesystem::path& path);

/// What to print for a failed parse of `app` from argv: an unknown command or option by its
/// name, with the nearest known one, before CLI11's own message (e.g. "--input is required").
std::string parse_error_message(const CLI::App& app, int argc, char** argv,
                                const CLI::ParseError& error);

}  // namespace markerservo::cli
