// docs/melfa.md: the melfa sink driving the controller simulator on loopback
// through the real control loop: a 50 mm square in x-y with a turn about z, and 0.3 s of lost
// replies on the third side. Writes melfa_path.csv and melfa_path.png into the folder given
// (default: the current one) and prints the sink's status.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "markerservo/eval/melfa_path_plot.hpp"
#include "markerservo/robot/melfa_sim.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/sinks/melfa_sink.hpp"

int main(int argc, char** argv) {
  using namespace markerservo;
  const std::filesystem::path out = argc > 1 ? argv[1] : ".";
  MelfaSimOptions sim_options;
  sim_options.port = 0;  // any free port
  MelfaSim sim(sim_options);
  MelfaSinkSettings config;  // the defaults of sinks.melfa
  config.port = sim.port();
  const LimitsSettings limits;  // the defaults of limits
  MelfaSink sink(config, limits);
  ControlLoop loop(limits, {std::ref<Sink>(sink)}, 100.0);
  loop.set_enabled(true);

  const auto drive = [&](double vx, double vy, double wz, double seconds) {
    Vector6d v;
    v << vx, vy, 0, 0, 0, wz;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      loop.submit(v, loop.now_s());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // NULL, feedback, seed
  drive(0.05, 0, 0.2, 1.0);
  drive(0, 0.05, 0, 1.0);
  sim.set_drop_all(true);  // the third side loses 0.3 s of replies
  drive(-0.05, 0, 0, 0.3);
  sim.set_drop_all(false);
  drive(-0.05, 0, 0, 0.7);
  drive(0, -0.05, -0.2, 1.0);
  drive(0, 0, 0, 0.3);
  const MelfaStatus status = sink.status();
  loop.stop();  // END
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  sim.stop();
  fmt::print("{}\n", describe(status, sink.name()));
  const MelfaSimStats s = sim.stats();
  fmt::print("sim: {} cycles, {} packets, {} moves, {} missed, {} dropped replies, state {}\n",
             s.cycles, s.packets, s.moves, s.missed, s.dropped, to_string(sim.state()));
  write_melfa_path_csv(sim.path(), out / "melfa_path.csv");
  write_melfa_path_plot(sim.path(), out / "melfa_path.png",
                        "melfa sink -> simulator: 50 mm square, 0.3 s of lost replies");
  fmt::print("wrote {} and {}\n", (out / "melfa_path.csv").string(),
             (out / "melfa_path.png").string());
  return 0;
}
