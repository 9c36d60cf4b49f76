// `markerservo melfa-sim`: a MELFA controller simulator (MXT over UDP) for the melfa sink.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <numbers>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/melfa_path_plot.hpp"
#include "markerservo/robot/melfa_sim.hpp"
#include "markerservo/robot/sim_arm.hpp"

namespace markerservo::cli {
namespace {

std::atomic<bool> g_interrupted{false};

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

struct MelfaSimArgs {
  ConfigOption config;
  std::string host = "127.0.0.1";
  std::optional<int> port;
  std::optional<double> cycle_ms;
  std::optional<double> filter_ms;
  double seconds = 0;
  bool keep_running = false;
  int error_after = 20;
  double delay_ms = 0;
  int drop_every = 0;
  bool immediate = false;
  std::string csv;
  std::string moves_csv;
  std::string path_png;
};

int run_melfa_sim(const MelfaSimArgs& a) {
  const Config config = config_or_default(a.config.path);
  MelfaSimOptions o;
  o.host = a.host;
  o.port = a.port.value_or(config.sinks.melfa.port);
  o.cycle_ms = a.cycle_ms.value_or(config.sinks.melfa.cycle_ms);
  o.filter_ms = a.filter_ms.value_or(config.sinks.melfa.filter_ms);
  o.q_home = SimArm::joints_from_degrees(config.robot.home_deg);
  o.error_after_missed = a.error_after;
  o.reply_delay_ms = a.delay_ms;
  o.drop_every = a.drop_every;
  o.reply_immediately = a.immediate;
  MelfaSim sim(o);
  fmt::print("melfa-sim: RV-6S on udp {}:{}, cycle {} ms{}, filter {} ms; Ctrl-C ends\n", o.host,
             sim.port(), o.cycle_ms, o.reply_immediately ? " (replies at once)" : "", o.filter_ms);
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  const auto start = std::chrono::steady_clock::now();
  auto last_print = start;
  MelfaSimState last_state = sim.state();
  std::size_t warnings_shown = 0;
  while (!g_interrupted.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    const MelfaSimState state = sim.state();
    const std::vector<std::string> warnings = sim.warnings();
    for (; warnings_shown < warnings.size(); ++warnings_shown) {
      fmt::print(stderr, "melfa-sim: warning: {}\n", warnings[warnings_shown]);
    }
    if (state != last_state) {
      fmt::print("melfa-sim: {}{}\n", to_string(state),
                 state == MelfaSimState::error ? fmt::format(" ({})", to_string(sim.error())) : "");
      last_state = state;
    }
    if (now - last_print > std::chrono::seconds(1)) {
      const MelfaSimStats s = sim.stats();
      const Eigen::Vector3d p = sim.tool_pose().translation() * 1000.0;
      fmt::print(
          "melfa-sim: {} cycles, {} packets, {} missed, {} garbage; tool at ({:.2f}, "
          "{:.2f}, {:.2f}) mm\n",
          s.cycles, s.packets, s.missed, s.garbage, p.x(), p.y(), p.z());
      last_print = now;
    }
    if (a.seconds > 0 && std::chrono::duration<double>(now - start).count() >= a.seconds) break;
    if (!a.keep_running && state == MelfaSimState::ended) break;
  }
  sim.stop();
  const MelfaSimStats s = sim.stats();
  fmt::print(
      "melfa-sim: {} ({}): {} cycles, {} packets, {} moves, {} missed, {} garbage, {} ignored, "
      "{} replies ({} dropped), {} at a joint limit, {} speed-limited\n",
      to_string(sim.state()), to_string(sim.error()), s.cycles, s.packets, s.moves, s.missed,
      s.garbage, s.ignored, s.replies, s.dropped, s.limit_hits, s.speed_limited);
  if (s.garbage > 50) fmt::print("melfa-sim: (warnings shown for the first 50 of {})\n", s.garbage);
  if (s.foreign > 0) fmt::print("melfa-sim: {} datagrams from other peers ignored\n", s.foreign);
  const std::vector<MelfaSimMove> moves = sim.moves();
  fmt::print("melfa-sim: {} MOVE targets received, peak commanded speed {:.1f} mm/s over 100 ms\n",
             moves.size(), 1000 * peak_speed(moves, 0.1));
  if (!a.moves_csv.empty()) {
    for_flag("--moves-csv", a.moves_csv, [&] { write_melfa_moves_csv(moves, a.moves_csv); });
    fmt::print("melfa-sim: moves csv {}\n", a.moves_csv);
  }
  const std::vector<MelfaSimSample> path = sim.path();
  if (!a.csv.empty()) {
    for_flag("--csv", a.csv, [&] { write_melfa_path_csv(path, a.csv); });
    fmt::print("melfa-sim: csv {}\n", a.csv);
  }
  if (!a.path_png.empty()) {
    for_flag("--path-png", a.path_png, [&] { write_melfa_path_plot(path, a.path_png); });
    fmt::print("melfa-sim: plot {}\n", a.path_png);
  }
  return 0;
}

}  // namespace

Action add_melfa_sim(CLI::App& app) {
  auto args = std::make_shared<MelfaSimArgs>();
  CLI::App* sub = app.add_subcommand(
      "melfa-sim",
      "Simulate a Mitsubishi MELFA controller (RV-6S) under real-time external control (MXT): "
      "answers the melfa sink over UDP, follows its MOVE targets through the arm's kinematics, "
      "limits and the Mxt filter, and logs the tool path. Ends on END, Ctrl-C or --seconds.");
  sub->add_option("--config", args->config.path,
                  "configuration file whose sinks.melfa (port, cycle_ms, filter_ms) and "
                  "robot.home_deg to use (default: built-in)");
  sub->add_option("--host", args->host, "address to bind (default 127.0.0.1)");
  require_integer(
      sub->add_option("--port", args->port, "UDP port (default sinks.melfa.port, 10000)"), 0,
      65535);
  sub->add_option("--cycle-ms", args->cycle_ms,
                  "controller cycle [ms] (default sinks.melfa.cycle_ms: 7.11 CR750/CR800-Q, 3.5 "
                  "CR800-R/D)");
  sub->add_option("--filter-ms", args->filter_ms,
                  "Mxt filter time constant [ms] (default sinks.melfa.filter_ms)");
  require_number(
      sub->add_option("--seconds", args->seconds, "stop after this long [s] (default: no limit)"),
      0.0);
  sub->add_flag("--keep-running", args->keep_running,
                "keep running after END (default: end with the sink's END)");
  require_integer(
      sub->add_option(
          "--error-after", args->error_after,
          "cycles without a packet before the controller stops with an error (default 20)"),
      1, 1000000);
  require_number(
      sub->add_option("--delay-ms", args->delay_ms, "delay every reply [ms] (fault injection)"),
      0.0, 10000.0);
  require_integer(
      sub->add_option("--drop-every", args->drop_every, "drop every n-th reply (fault injection)"),
      0);
  sub->add_flag("--immediate", args->immediate,
                "answer every packet the moment it arrives, not at the cycle's end (a controller "
                "without pacing: the runaway case); the arm still moves once per cycle");
  sub->add_option("--moves-csv", args->moves_csv,
                  "write every MOVE target received: time_s (receive time), x y z [mm]");
  sub->add_option("--csv", args->csv,
                  "write the tool path per cycle: time_s, state, target and tool x y z [mm], "
                  "tool a b c [rad], q1..q6 [rad]");
  sub->add_option("--path-png", args->path_png,
                  "plot the tool's and the target's x, y, z over time into this PNG");
  return [args] { return run_melfa_sim(*args); };
}

}  // namespace markerservo::cli
