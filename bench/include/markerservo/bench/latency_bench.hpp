#pragma once
// The latency benchmark: a paced synthetic source through detection, the control law and a
// real ControlLoop with a real sink, timed from each frame's capture to the command leaving
// the safety layer and to the sink's send() returning.

#include <cstdint>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/safety/latency_stats.hpp"

namespace markerservo::bench {

/// What the latency benchmark runs.
struct LatencyBenchOptions {
  std::vector<double> rates_fps{30.0, 60.0};  ///< source rates, one run each [frames/s]
  double seconds = 10.0;                      ///< length of each run [s] (> 0)
  cv::Size size{640, 480};                    ///< frame size [px]
  std::string scenario = "tour";              ///< scenario the clip is rendered from
  std::string lighting = "afternoon";         ///< lighting preset
  int clip_frames = 30;                       ///< consecutive frames rendered once [>= 2]
  int supersample = 1;                        ///< rays per pixel along each axis [1..8]
};

/// One rate's figures. Every stage is per frame except send (per command the sink took).
struct LatencyRateResult {
  double fps = 0;                  ///< the source's rate [frames/s]
  std::uint64_t frames = 0;        ///< frames handed out
  std::uint64_t armed_frames = 0;  ///< of them, with the controller armed
  std::uint64_t commands = 0;      ///< frames whose twist was a command (law status ok)
  LatencySummary frame_wait;       ///< frame due (its capture time) -> handed out [ms]
  LatencySummary detection;        ///< the detector on the frame [ms]
  LatencySummary control_law;      ///< ServoController::update and to_robot [ms]
  LatencySummary tick_wait;        ///< submit() -> the first command from it (the loop's) [ms]
  LatencySummary send;             ///< one send() of the sink [ms]
  LatencySummary to_command;       ///< capture -> the command out of the safety layer [ms]
  LatencySummary to_sent;          ///< capture -> the sink's send() of it returned [ms]
  std::uint64_t superseded = 0;    ///< frames no tick used
  std::uint64_t received = 0;      ///< datagrams the loopback receiver read
};

/// The whole answer.
struct LatencyBenchReport {
  std::string cpu;         ///< CPU model
  std::string sink;        ///< the sink's name, "udp:127.0.0.1:PORT"
  double control_hz = 0;   ///< the control loop's rate (robot.rate_hz) [Hz]
  int opencv_threads = 0;  ///< OpenCV's threads while running (cv::getNumThreads)
  LatencyBenchOptions options;
  std::vector<LatencyRateResult> rates;  ///< in the order of options.rates_fps
};

/// Where run_latency_bench is: "render" (done, total frames) or "run" (the rate, seconds done).
struct LatencyBenchProgress {
  std::string stage;  ///< "render" or "run"
  double fps = 0;     ///< the rate being run [frames/s]
  int done = 0;       ///< frames rendered, or whole seconds run
  int total = 0;      ///< frames to render, or seconds to run
};

/// Renders the clip once, then for each rate plays it back and forth in real time (frame i
/// handed out when it is due, start + i / fps, its capture time that due time) through the
/// fast detector with tracking, the configured control law (armed on the first frames that
/// show the board whole), and a ControlLoop at robot.rate_hz with the dead-man held, whose
/// sink is a UdpSink to a receiver on a loopback socket. Throws Error for bad options
/// (naming them) and what the renderer or the detector throws.
[[nodiscard]] LatencyBenchReport run_latency_bench(
    const Config& config, const LatencyBenchOptions& options,
    const std::function<void(const LatencyBenchProgress&)>& progress = {});

}  // namespace markerservo::bench
