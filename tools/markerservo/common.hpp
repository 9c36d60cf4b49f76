#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <limits>
#include <string>

#include "markerservo/config/config.hpp"

namespace markerservo::cli {

/// The config named by --config, or the built-in default when the path is empty.
Config config_or_default(const std::string& path);

/// Options shared by the subcommands that read a config.
struct ConfigOption {
  std::string path;  ///< --config; empty means the built-in default
};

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
/// that a command fails before its work rather than after it; throws Error naming `option`
/// ("--report = out/r: cannot write into this folder (Not a directory)").
void check_writable_folder(const std::string& option, const std::filesystem::path& path);

/// Checks that the file `path` can be written, leaving an existing one as it is; throws
/// Error naming `option` ("--json = /x/e.json: cannot write this file").
void check_writable_file(const std::string& option, const std::filesystem::path& path);

/// What to print for a failed parse of `app` from argv: an unknown command or option by its
/// name, with the nearest known one, before CLI11's own message (e.g. "--input is required").
std::string parse_error_message(const CLI::App& app, int argc, char** argv,
                                const CLI::ParseError& error);

}  // namespace markerservo::cli
