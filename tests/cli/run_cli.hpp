#pragma once
// Runs the real markerservo program for the CLI tests.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace markerservo::test {

struct CliResult {
  int code = -1;
  std::string output;  // stdout and stderr
};

/// Runs a shell command line; exit code and everything it printed to stdout.
inline CliResult run_shell(const std::string& command) {
  CliResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.output.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `markerservo ARGS` through the shell; exit code and everything it printed.
inline CliResult run_cli(const std::string& args) {
  return run_shell(std::string(MARKERSERVO_CLI) + " " + args + " 2>&1");
}

/// Whether xvfb-run (Debian's xvfb and xauth) is there to run a window under.
inline bool have_xvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

/// Runs `markerservo ARGS` under a fresh virtual X server; -a picks a free display number
/// from `offset` + one of this process's own on, so that tests started at the same moment
/// (ctest -j) stay off each other's display.
inline CliResult run_in_xvfb(const std::string& args, int offset = 0) {
  const int first_display = 100 + static_cast<int>((::getpid() + offset) % 5000);
  return run_shell("xvfb-run -a -n " + std::to_string(first_display) +
                   " -s '-screen 0 1600x900x24' " + std::string(MARKERSERVO_CLI) + " " + args +
                   " 2>&1");
}

/// 300 frames of `synth --scenario axes --lighting clean` (30 fps, 640x480), rendered once per
/// test run by the CTest fixture `footage` (tests/CMakeLists.txt). Runs with a real sink read
/// it instead of a live `synth:` input: under the sanitizers the renderer is slower than real
/// time, and late frames rightly halt every sink.
inline std::string test_footage() {
  const std::string path = MARKERSERVO_TEST_FOOTAGE;
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error("no test footage at " + path +
                             ": run the tests through ctest, whose fixture renders it");
  }
  return path;
}

}  // namespace markerservo::test
