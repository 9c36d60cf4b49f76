// markerservo: a camera and a board of coloured markers as a 6-DOF robot controller.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <map>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/core/error.hpp"

namespace {

/// The exit code of an Error: 2 for bad usage (a flag, a config value, an input that is
/// wrong), 1 for a run-time failure (an output, a device or a connection that failed).
/// Signals end a run with 130 (SIGINT) and 143 (SIGTERM) through the commands themselves.
int exit_code(const markerservo::Error& e) {
  return e.kind() == markerservo::ErrorKind::usage ? 2 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "markerservo: turns a camera and a hand-held board of coloured markers into a 6-DOF "
      "controller for industrial robots.\nRun `markerservo <command> --help` for a command's "
      "options.",
      "markerservo"};
  app.require_subcommand(1);
  std::map<const CLI::App*, markerservo::cli::Action> actions;
  const auto add = [&](markerservo::cli::Action (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    markerservo::cli::Action action = adder(app);
    actions[app.get_subcommands({}).at(before)] = std::move(action);
  };
  add(markerservo::cli::add_demo);
  add(markerservo::cli::add_run);
  add(markerservo::cli::add_board);
  add(markerservo::cli::add_detect);
  add(markerservo::cli::add_synth);
  add(markerservo::cli::add_eval);
  add(markerservo::cli::add_calibrate);
  add(markerservo::cli::add_calibrate_camera);
  add(markerservo::cli::add_melfa_sim);
#ifdef MARKERSERVO_WITH_BENCH
  add(markerservo::cli::add_bench);
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are successes; anything else is bad usage: exit code 2.
    if (e.get_exit_code() == 0) return app.exit(e);
    const CLI::App* sub = app.get_subcommands().empty() ? nullptr : app.get_subcommands().front();
    fmt::print(stderr, "markerservo: error: {}\nRun `markerservo {}--help` for the options.\n",
               markerservo::cli::parse_error_message(app, argc, argv, e),
               sub ? sub->get_name() + " " : std::string());
    return 2;
  } catch (const markerservo::Error& e) {
    // An option's value out of its range (common.hpp's checks).
    fmt::print(stderr, "markerservo: error: {}\n", e.what());
    return exit_code(e);
  }
  try {
    for (const CLI::App* sub : app.get_subcommands()) {
      return actions.at(sub)();
    }
  } catch (const markerservo::Error& e) {
    fmt::print(stderr, "markerservo: {}: {}\n",
               e.kind() == markerservo::ErrorKind::usage ? "error" : "failed", e.what());
    return exit_code(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "markerservo: failed: {}\n", e.what());
    return 1;
  }
  return 2;
}
