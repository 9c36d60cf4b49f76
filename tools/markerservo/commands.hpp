#pragma once
// The subcommands of the markerservo program. Each add_* registers its options on `app`
// and returns the action to run when that subcommand was chosen. The program is a thin
// layer: parsing, wiring and printing; every algorithm lives in the library.

#include <CLI/CLI.hpp>
#include <functional>

namespace markerservo::cli {

using Action = std::function<int()>;

Action add_board(CLI::App& app);
Action add_synth(CLI::App& app);
Action add_detect(CLI::App& app);
Action add_eval(CLI::App& app);
Action add_run(CLI::App& app);
Action add_demo(CLI::App& app);
Action add_melfa_sim(CLI::App& app);
Action add_calibrate(CLI::App& app);
Action add_calibrate_camera(CLI::App& app);
Action add_bench(CLI::App& app);  // only with MARKERSERVO_BUILD_BENCH (bench/)

}  // namespace markerservo::cli
