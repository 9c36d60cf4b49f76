#include "common.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/view/live_view.hpp"

namespace markerservo::cli {

std::string latency_text(const LatencySummary& s) {
  if (s.count == 0) return "no frame measured";
  return fmt::format("median {:.1f} ms, p95 {:.1f} ms, max {:.1f} ms over {} frames{}", s.median_ms,
                     s.p95_ms, s.max_ms, s.count,
                     s.sampled ? " (median and p95 of a uniform sample of them)" : "");
}
namespace {

/// Edit distance of two short words (insertions, deletions, substitutions).
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean X?)" for the nearest of `known` within a third of the word, else "".
std::string did_you_mean(const std::string& word, const std::vector<std::string>& known) {
  const std::string* best = nullptr;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(word, k);
    if (d < best_distance) {
      best_distance = d;
      best = &k;
    }
  }
  return best ? fmt::format(" (did you mean {}?)", *best) : std::string();
}

std::vector<std::string> command_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names.push_back(sub->get_name());
  }
  return names;
}

std::vector<std::string> option_names(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  }
  return names;
}

}  // namespace

std::optional<Error> with_flag(const FlagOf& flag, const Error& error) {
  if (flag.value.empty()) return std::nullopt;
  const std::string_view what = error.what();
  for (const std::string& head : {flag.value, fmt::format("\"{}\"", flag.value)}) {
    if (what.size() > head.size() && what.substr(0, head.size()) == head &&
        what[head.size()] == ':') {
      return Error(fmt::format("{} = {}", flag.flag, what), error.kind());
    }
  }
  return std::nullopt;
}

Error with_flags(std::initializer_list<FlagKey> keys, const Error& error) {
  // A key stands alone: after the start, a space or a bracket, before a space, a bracket, a
  // comma, a colon or the end (never inside a path such as /tmp/dpi/b.png).
  const auto before_ok = [](char c) { return c == ' ' || c == '[' || c == '('; };
  const auto after_ok = [](char c) {
    return c == ' ' || c == ']' || c == ')' || c == ',' || c == ':';
  };
  std::string text = error.what();
  for (const FlagKey& k : keys) {
    for (std::size_t at = text.find(k.key); at != std::string::npos; at = text.find(k.key, at)) {
      const std::size_t end = at + k.key.size();
      if ((at > 0 && !before_ok(text[at - 1])) || (end < text.size() && !after_ok(text[end]))) {
        at = end;
        continue;
      }
      text.replace(at, k.key.size(), k.flag);
      at += k.flag.size();
    }
  }
  return Error(text, error.kind());
}

void open_window_or_headless(const std::string& name) {
  try {
    open_window_or_throw(name);
  } catch (const Error& e) {
    throw Error(fmt::format("{}: use --headless", e.what()), e.kind());
  }
}

std::unique_ptr<FrameSource> open_input_for(const std::string& name, const std::string& input,
                                            const Config& config, CaptureOptions capture) {
  // On a terminal a report starts on a line of its own: the progress line may stand there.
  const bool tty = isatty(fileno(stderr)) != 0;
  capture.stream.report = [name, tty](const std::string& message) {
    fmt::print(stderr, "{}{}: {}\n", tty ? "\n" : "", name, message);
  };
  return for_flag("--input", hide_passwords(input),
                  [&] { return open_input(input, config, capture); });
}

Config config_or_default(const std::string& path) {
  if (path.empty()) return default_config();
  return for_flag("--config", path, [&] { return load_config(path); });
}

void check_writable_folder(const std::string& option, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  const std::filesystem::path probe = path / ".markerservo_write_check";
  if (!ec) {
    std::ofstream(probe) << "";
    if (!std::filesystem::exists(probe)) ec = std::make_error_code(std::errc::permission_denied);
    std::filesystem::remove(probe, ec);
  }
  if (ec) {
    throw Failure(fmt::format("{} = {}: cannot write into this folder ({})", option, path.string(),
                              ec.message()));
  }
}

void check_writable_file(const std::string& option, const std::filesystem::path& path) {
  const bool existed = std::filesystem::exists(path);
  const bool ok = static_cast<bool>(std::ofstream(path, std::ios::app));
  if (!existed && ok) std::filesystem::remove(path);
  if (!ok) throw Failure(fmt::format("{} = {}: cannot write this file", option, path.string()));
}

void add_target_size_options(CLI::App* sub, TargetArgs& args) {
  require_integer(sub->add_option("--rows", args.rows,
                                  "the target's points down it: a chessboard's inner corners (one "
                                  "fewer than its rows of squares) or rows of dots, 2..50")
                      ->capture_default_str(),
                  2, 50);
  require_integer(sub->add_option("--columns", args.columns,
                                  "the target's points along a row: inner corners or dots, 2..50")
                      ->capture_default_str(),
                  2, 50);
  require_number(sub->add_option("--square-mm", args.square_mm,
                                 "a chessboard's square side or the dots' pitch [mm] (asymmetric "
                                 "grid: the distance between its rows), 1..1000")
                     ->capture_default_str(),
                 1.0, 1000.0);
  sub->add_option("--dictionary", args.dictionary,
                  fmt::format("charuco: the ArUco codes in its white squares (OpenCV's DICT_ "
                              "names without DICT_): {}",
                              enum_names_text<ArucoDictionary>(" | ")))
      ->capture_default_str()
      ->check(CLI::IsMember(enum_name_list<ArucoDictionary>()));
  require_number(sub->add_option("--marker-ratio", args.marker_ratio,
                                 "charuco: a code's side over the square's, 0.3..0.9")
                     ->capture_default_str(),
                 0.3, 0.9);
}

void add_target_options(CLI::App* sub, TargetArgs& args) {
  sub->add_option("--pattern", args.pattern,
                  fmt::format("the calibration target: {}", enum_names_text<TargetPattern>(" | ")))
      ->capture_default_str()
      ->check(CLI::IsMember(enum_name_list<TargetPattern>()));
  add_target_size_options(sub, args);
}

CalibrationTarget target_of(const TargetArgs& args) {
  const std::optional<TargetPattern> pattern = parse_enum<TargetPattern>(args.pattern);
  if (!pattern) {
    throw Error(fmt::format("--pattern = {}: must be one of {}", args.pattern,
                            enum_names_text<TargetPattern>()));
  }
  const std::optional<ArucoDictionary> dictionary = parse_enum<ArucoDictionary>(args.dictionary);
  if (!dictionary) {
    throw Error(fmt::format("--dictionary = {}: must be one of {}", args.dictionary,
                            enum_names_text<ArucoDictionary>()));
  }
  CalibrationTarget t{*pattern,          args.rows,  args.columns, args.square_mm / 1000,
                      args.marker_ratio, *dictionary};
  for_keys({{"--rows", "rows"},
            {"--columns", "columns"},
            {"--square-mm", "spacing"},
            {"--marker-ratio", "marker_ratio"},
            {"--dictionary", "dictionary"}},
           [&] { check_target(t); });
  return t;
}

std::string describe_target(const CalibrationTarget& t) {
  const double mm = t.spacing * 1000;
  switch (t.pattern) {
    case TargetPattern::chessboard:
      return fmt::format("chessboard of {} x {} inner corners, {:g} mm squares", t.columns, t.rows,
                         mm);
    case TargetPattern::circles:
      return fmt::format("grid of {} x {} dots, {:g} mm apart", t.columns, t.rows, mm);
    case TargetPattern::asymmetric_circles:
      return fmt::format("asymmetric grid of {} x {} dots, rows {:g} mm apart", t.columns, t.rows,
                         mm);
    case TargetPattern::charuco:
      return fmt::format(
          "ChArUco board of {} x {} inner corners, {:g} mm squares, {} codes of {:g} mm", t.columns,
          t.rows, mm, enum_name(t.dictionary), mm * t.marker_ratio);
  }
  return "target";
}

CLI::Option* require_integer(CLI::Option* option, long long lo, long long hi) {
  const std::string allowed = hi == std::numeric_limits<long long>::max()
                                  ? fmt::format("an integer >= {}", lo)
                                  : fmt::format("an integer in [{}, {}]", lo, hi);
  const std::string name = option->get_name();
  option->check(CLI::Validator(
      [name, allowed, lo, hi](std::string& text) {
        long long value = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        if (ec != std::errc() || ptr != end || value < lo || value > hi) {
          throw Error(fmt::format("{} = {}: must be {}", name, text, allowed));
        }
        return std::string();
      },
      hi == std::numeric_limits<long long>::max() ? fmt::format(">= {}", lo)
                                                  : fmt::format("in [{}, {}]", lo, hi)));
  return option;
}

CLI::Option* require_number(CLI::Option* option, double lo, double hi, bool lo_open) {
  const std::string allowed =
      std::isinf(hi) ? fmt::format("a number {} {}", lo_open ? ">" : ">=", lo)
                     : fmt::format("a number in {}{}, {}]", lo_open ? "(" : "[", lo, hi);
  const std::string name = option->get_name();
  option->check(CLI::Validator(
      [name, allowed, lo, hi, lo_open](std::string& text) {
        std::size_t used = 0;
        double value = std::numeric_limits<double>::quiet_NaN();
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        const bool above = lo_open ? value > lo : value >= lo;
        if (used != text.size() || text.empty() || !std::isfinite(value) || !above || value > hi) {
          throw Error(fmt::format("{} = {}: must be {}", name, text, allowed));
        }
        return std::string();
      },
      std::isinf(hi) ? fmt::format("{} {}", lo_open ? ">" : ">=", lo)
                     : fmt::format("in {}{}, {}]", lo_open ? "(" : "[", lo, hi)));
  return option;
}

std::string parse_error_message(const CLI::App& app, int argc, char** argv,
                                const CLI::ParseError& error) {
  // The first word that is no option names the command; CLI11 only says one is required.
  const std::vector<std::string> commands = command_names(app);
  if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
    const std::string word = argv[1];
    if (std::find(commands.begin(), commands.end(), word) == commands.end()) {
      const std::string hint = did_you_mean(word, commands);
      return hint.empty() ? fmt::format("unknown command '{}'; the commands are {}", word,
                                        fmt::join(commands, ", "))
                          : fmt::format("unknown command '{}'{}", word, hint);
    }
  }
  if (app.get_subcommands().empty() && dynamic_cast<const CLI::RequiredError*>(&error)) {
    return fmt::format("a command is required, one of {}", fmt::join(commands, ", "));
  }
  // An unknown option first: a misspelt --input would otherwise read "--input is required".
  const CLI::App* sub = app.get_subcommands().empty() ? &app : app.get_subcommands().front();
  for (const std::string& arg : sub->remaining()) {
    if (arg.size() < 2 || arg[0] != '-' || std::isdigit(static_cast<unsigned char>(arg[1]))) {
      continue;
    }
    const std::string flag = arg.substr(0, arg.find('='));
    const std::string where = sub == &app ? std::string() : " for " + sub->get_name();
    return fmt::format("unknown option '{}'{}{}", flag, where,
                       did_you_mean(flag, option_names(*sub)));
  }
  return error.what();
}

}  // namespace markerservo::cli
