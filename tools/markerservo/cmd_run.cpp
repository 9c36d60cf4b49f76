// `markerservo run`: frames in, the controller's twist out, through the safety layer to the
// sinks.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <mutex>
#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "common.hpp"
#include "detection_job.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/tool_path.hpp"
#include "markerservo/eval/twist_csv.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/safety/enabling_device.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/sinks/melfa_sink.hpp"
#include "markerservo/sinks/spnav_server.hpp"
#include "markerservo/source/stream_source.hpp"
#include "markerservo/view/live_view.hpp"
#include "sink_factory.hpp"
#include "stop_signal.hpp"
#include "view_hooks.hpp"

namespace markerservo::cli {
namespace {

struct RunArgs {
  DetectorArgs detector;
  bool headless = false;
  std::string csv;
  int arm_frame = -1;
  std::vector<std::string> sinks;
  bool enable = false;
  std::string enable_device;
  std::string enable_key;
  std::string pace = "auto";
  std::string tool_csv;
  std::string tool_plot;
  bool no_auto_arm = false;
  std::string keys;
  std::string screenshot;
};

constexpr const char* kWindow = "markerservo run";

/// How long one space event of the live window enables the loop [s]. The OS repeats a held
/// key after its repeat delay (X server default 660 ms, GNOME 500 ms, KDE 600 ms) every 25-40
/// ms; cv::waitKey reports no release, so the key is held while its events keep coming. The
/// lease bridges a repeat delay of up to 0.5 s (a longer one halts once, briefly, after the
/// first press) and is what the robot may still move after the release, plus one frame.
constexpr double kWindowKeyLease_s = 0.5;

/// Hands out the frames of another source until stop() and notes when each was read, for
/// the live view's quit key and its latency figure.
class StoppableSource final : public FrameSource {
 public:
  explicit StoppableSource(std::unique_ptr<FrameSource> inner) : inner_(std::move(inner)) {}
  std::optional<cv::Mat> next() override {
    if (stopped_) return std::nullopt;
    std::optional<cv::Mat> frame = inner_->next();
    read_at_ = std::chrono::steady_clock::now();
    return frame;
  }
  double fps() const override { return inner_->fps(); }
  cv::Size size() const override { return inner_->size(); }
  std::string description() const override { return inner_->description(); }
  std::optional<int> frame_count() const override { return inner_->frame_count(); }
  std::optional<FrameTruth> truth() const override { return inner_->truth(); }
  std::chrono::steady_clock::time_point capture_time() const override {
    return inner_->capture_time();
  }
  bool live() const override { return inner_->live(); }
  void interrupt() override { stop(); }
  /// Ends the sequence: the next next() returns nullopt, and so does one that waits for a
  /// stream to come back. From any thread.
  void stop() {
    stopped_.store(true);
    inner_->interrupt();
  }
  [[nodiscard]] bool stopped() const { return stopped_.load(); }
  [[nodiscard]] std::chrono::steady_clock::time_point read_at() const { return read_at_; }

 private:
  std::unique_ptr<FrameSource> inner_;
  std::atomic<bool> stopped_{false};  // set by the quit key or by a signal's watcher thread
  std::chrono::steady_clock::time_point read_at_;
};

// The key code cv::waitKey reports for Esc.
constexpr int kEscKey = 27;

// The frame rate [frames/s] a run paces a source at that does not tell its own.
constexpr double kDefaultFps = 30.0;

// The live view's frame rate is a running mean: this much of its last value, and this much
// of the newest frame's rate (about the last ten frames).
constexpr double kFpsKeep = 0.9;
constexpr double kFpsNew = 0.1;

/// Wraps the setup's source in a StoppableSource; returns it.
StoppableSource* make_stoppable(DetectionSetup& setup) {
  auto stoppable = std::make_unique<StoppableSource>(std::move(setup.source));
  StoppableSource* source = stoppable.get();
  setup.source = std::move(stoppable);
  return source;
}

/// Checks the options that go together, before anything opens (`screenshot`: --screenshot
/// is given); throws Error naming them. The enabling device's key code with --enable-device.
std::optional<unsigned> check_run_args(const RunArgs& a, bool window, bool screenshot) {
  if (!window && (!a.keys.empty() || screenshot)) {
    throw Error("--keys/--screenshot: act on the live window; drop --headless");
  }
  if (window && !display_available()) {
    throw Error("no display (neither DISPLAY nor WAYLAND_DISPLAY is set): use --headless");
  }
  if ((!a.tool_csv.empty() || !a.tool_plot.empty()) &&
      std::find(a.sinks.begin(), a.sinks.end(), "sim") == a.sinks.end()) {
    throw Error("--tool-path/--tool-plot: need the simulated arm, --sink sim");
  }
  if (!a.tool_csv.empty()) check_writable_file("--tool-path", a.tool_csv);
  if (!a.tool_plot.empty()) check_writable_file("--tool-plot", a.tool_plot);
  if (!a.enable_key.empty() && a.enable_device.empty()) {
    throw Error(fmt::format("--enable-key = {}: needs --enable-device", a.enable_key));
  }
  if (a.enable_device.empty()) return std::nullopt;
  if (a.enable_key.empty()) {
    throw Error(fmt::format(
        "--enable-device = {}: needs --enable-key, the code name of its key (e.g. KEY_B for "
        "a foot pedal, BTN_TRIGGER for a joystick; evtest shows them)",
        a.enable_device));
  }
  if (a.enable) {
    throw Error(
        "--enable and --enable-device: choose one (--enable holds the dead-man for "
        "the whole run)");
  }
  if (a.sinks.empty()) {
    throw Error(fmt::format("--enable-device = {}: drives the sinks' dead-man; add a --sink",
                            a.enable_device));
  }
  return for_flag("--enable-key", a.enable_key, [&] { return enable_key_code(a.enable_key); });
}

/// The sinks of a run, in the order of their --sink options.
struct RunSinks {
  std::vector<std::unique_ptr<Sink>> sinks;
  std::vector<std::reference_wrapper<Sink>> refs;
  SimArmSink* sim = nullptr;  // the simulated arm among them, if any
};

/// Opens the sinks; names the socket of a space-mouse server on stderr.
RunSinks open_sinks(const std::vector<std::string>& specs, const Config& config) {
  RunSinks r;
  for (const std::string& spec : specs) {
    // The factory names --sink itself; the sinks' own messages begin with the spec.
    r.sinks.push_back(for_flags({{"--sink", spec}}, [&] { return make_sink(spec, config); }));
    r.refs.emplace_back(*r.sinks.back());
    if (auto* s = dynamic_cast<SimArmSink*>(r.sinks.back().get())) r.sim = s;
    if (const auto* s = dynamic_cast<const SpnavServer*>(r.sinks.back().get())) {
      fmt::print(stderr,
                 "run: space-mouse socket {}: start libspnav programs with SPNAV_SOCKET={}\n",
                 s->path(), s->path());
    }
  }
  return r;
}

/// Whether the control loop runs on the scene's clock. A synthetic scene renders its frames
/// in batches, slower than real time on a small machine: on the steady clock the watchdog
/// halts the simulated arm between batches. For the simulated arm alone the scene's own
/// clock (frame i at i / fps) is the honest one; a real sink keeps the steady clock, where a
/// slow render is a stall and is halted.
bool runs_on_scene_clock(const RunArgs& a) {
  return a.detector.input.rfind("synth:", 0) == 0 && !a.sinks.empty() &&
         std::all_of(a.sinks.begin(), a.sinks.end(),
                     [](const std::string& s) { return s == "sim"; });
}

/// Starts the control loop over the sinks, on the scene's clock or the steady one.
void start_loop(const Config& config, RunSinks& sinks, bool scene_clock,
                std::optional<ControlLoop>& loop) {
  loop.emplace(config.limits, sinks.refs, config.robot.rate_hz,
               scene_clock ? ControlLoop::LoopClock::simulated : ControlLoop::LoopClock::steady);
  if (scene_clock) {
    fmt::print(stderr, "run: synth input: the control loop runs in the scene's time\n");
  }
}

/// Gives the loop's dead-man to what holds it: --enable, the enabling device (opened into
/// `device`), or nothing (the window's space key, or zero commands); says which on stderr.
void hand_dead_man(const RunArgs& a, bool window, std::optional<unsigned> enable_code,
                   ControlLoop& loop, std::optional<EnablingDevice>& device) {
  loop.set_enabled(a.enable);
  if (enable_code) {
    for_flag("--enable-device", a.enable_device,
             [&] { device.emplace(a.enable_device, *enable_code, loop); });
    fmt::print(stderr, "run: enabling device: {}: motion only while it is held\n",
               device->description());
    if (device->status().down_at_start) {
      fmt::print(stderr, "run: {} is down at the start: release it and press it again\n",
                 a.enable_key);
    }
  } else if (a.enable) {
    std::vector<std::string> real;
    for (const std::string& spec : a.sinks) {
      if (spec != "sim") real.push_back(spec);
    }
    if (!real.empty()) {
      fmt::print(stderr,
                 "run: --enable: motion is enabled for the whole run without an enabling "
                 "device ({}); use --enable-device to hold it\n",
                 fmt::join(real, ", "));
    }
  } else {
    fmt::print(stderr, "run: the dead-man is released ({}): the sinks get zero commands\n",
               window ? "hold space in the window to move" : "no --enable, no --enable-device");
  }
}

/// The control loop a signal stops, once it is there and while it lives: the signal's
/// watcher thread and the frame loop share it.
class LoopStopper {
 public:
  /// The loop to stop from now on; nullptr: none (a late signal must not reach a loop
  /// that is being destroyed).
  void set(ControlLoop* loop) {
    const std::lock_guard lock(mutex_);
    loop_ = loop;
  }
  /// Stops the loop, if there is one.
  void stop() {
    const std::lock_guard lock(mutex_);
    if (loop_ != nullptr) loop_->stop();
  }

 private:
  std::mutex mutex_;
  ControlLoop* loop_ = nullptr;
};

/// What the frame loop of a run works with.
struct RunWiring {
  const RunArgs& a;
  const Config& config;
  ServoController& controller;
  StoppableSource& source;
  std::optional<TwistCsvWriter>& csv;
  std::optional<ControlLoop>& loop;
  std::optional<EnablingDevice>& device;
  const KeyScript& keys;
  const std::optional<ScreenshotSpec>& screenshot;
  bool window;       // the live window is open
  bool window_key;   // its space key enables
  bool scene_clock;  // the loop runs on the scene's clock (runs_on_scene_clock)
  bool realtime;     // frames are paced at the source's rate
  double fps;        // the source's rate [frames/s]
};

/// The run's frame loop: arms, updates the controller, feeds the control loop and the live
/// view, and counts what it did.
class RunFrames {
 public:
  explicit RunFrames(const RunWiring& w) : w_(w), enabled_(w.a.enable) {}

  /// Handles frame `i` and its detection `d`.
  void on_frame(int i, const cv::Mat& frame, const Detection& d);

  int armed_at = -1, valid = 0, frames = 0;
  std::array<int, 4> statuses{};  // frames per LawStatus

 private:
  void handle_key(int i, int key, const Detection& d);
  void update_enabled(int i);
  [[nodiscard]] std::string enable_source() const;
  void show(int i, const cv::Mat& frame, const Detection& d, const ServoOutput& out,
            const Vector6d& robot);

  const RunWiring& w_;
  // The live window's space key: each of its events enables until this time (steady clock);
  // the loop holds the same deadline and judges it itself.
  std::chrono::steady_clock::time_point key_until_{};
  bool enabled_;
  std::optional<EnableKeyState> device_state_;
  double shown_fps_ = 0;
  std::chrono::steady_clock::time_point last_shown_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void RunFrames::on_frame(int i, const cv::Mat& frame, const Detection& d) {
  update_enabled(i);
  // Arm at the first frame (from --arm-frame on) that shows the whole board.
  if (!w_.a.no_auto_arm && armed_at < 0 && i >= std::max(0, w_.a.arm_frame) &&
      w_.controller.arm(d)) {
    armed_at = i;
  }
  const ServoOutput out = w_.controller.update(d);
  ++frames;
  valid += out.valid() ? 1 : 0;
  ++statuses[static_cast<std::size_t>(out.status)];
  const Vector6d robot = w_.controller.to_robot(out.twist);
  if (w_.csv) for_flag("--csv", w_.a.csv, [&] { w_.csv->write(i, out, robot); });
  if (w_.loop) {
    // The watchdog judges the frame's age from its capture, not from now: a camera that
    // buffers or a pipeline that falls behind is halted. In the scene's time, the frame is
    // due at i / fps.
    w_.loop->submit(out.valid() ? std::optional<Vector6d>(robot) : std::nullopt,
                    w_.scene_clock ? i / w_.fps : w_.loop->to_loop_time(w_.source.capture_time()));
  }
  if (w_.window) show(i, frame, d, out, robot);
  if (w_.realtime) {
    std::this_thread::sleep_until(start_ + std::chrono::duration<double>((i + 1) / w_.fps));
  }
}

// The live view's keys: a arms on this frame's detection, space held enables, q or
// Esc (or closing the window) quits.
void RunFrames::handle_key(int i, int key, const Detection& d) {
  if (key == 'a') {
    if (w_.controller.arm(d)) {
      if (armed_at < 0) armed_at = i;
      fmt::print("run: frame {}: armed (key a)\n", i);
    } else {
      fmt::print("run: frame {}: key a: not armed, {}/4 markers found (all four needed)\n", i,
                 d.found());
    }
  } else if (key == ' ') {
    if (!w_.window_key) {
      fmt::print("run: frame {}: space does nothing: {} enables\n", i,
                 w_.a.enable ? "--enable" : w_.a.enable_key);
      return;
    }
    key_until_ = std::chrono::steady_clock::now() +
                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(kWindowKeyLease_s));
    if (w_.loop) w_.loop->set_enabled_until(w_.loop->now_s() + kWindowKeyLease_s);
    if (!enabled_) fmt::print("run: frame {}: ENABLED (space held)\n", i);
    enabled_ = true;
  } else if (key == 'q' || key == kEscKey) {
    fmt::print("run: frame {}: quit (key {})\n", i, key == kEscKey ? "Esc" : "q");
    w_.source.stop();
  }
}

// What enables now, for the status line and the messages on a change.
void RunFrames::update_enabled(int i) {
  if (w_.window_key && enabled_ && std::chrono::steady_clock::now() >= key_until_) {
    enabled_ = false;
    fmt::print("run: frame {}: disabled (space released)\n", i);
  }
  if (!w_.device) return;
  const EnablingDeviceStatus st = w_.device->status();
  if (device_state_ != st.state) {
    if (st.state == EnableKeyState::failed) {
      fmt::print(stderr, "run: frame {}: halted: the enabling device failed ({}); retrying\n", i,
                 st.last_error);
    } else {
      fmt::print("run: frame {}: {} ({} {})\n", i,
                 st.state == EnableKeyState::held ? "ENABLED" : "disabled", w_.a.enable_key,
                 to_string(st.state));
    }
    device_state_ = st.state;
  }
  enabled_ = st.state == EnableKeyState::held;
}

std::string RunFrames::enable_source() const {
  if (w_.device) return enabled_ ? w_.a.enable_key : "hold " + w_.a.enable_key;
  if (w_.a.enable) return std::string("--enable");
  return std::string(enabled_ ? "space" : "hold space");
}

// The live window: the frame with its status, a screenshot when asked, and its keys.
void RunFrames::show(int i, const cv::Mat& frame, const Detection& d, const ServoOutput& out,
                     const Vector6d& robot) {
  const auto now = std::chrono::steady_clock::now();
  const double dt = std::chrono::duration<double>(now - last_shown_).count();
  last_shown_ = now;
  if (dt > 0) shown_fps_ = shown_fps_ > 0 ? kFpsKeep * shown_fps_ + kFpsNew / dt : 1 / dt;
  LiveStatus status;
  status.armed = w_.controller.armed();
  status.enabled = enabled_;
  status.enable_source = enable_source();
  status.found = d.found();
  status.fps = shown_fps_;
  status.latency_ms = std::chrono::duration<double, std::milli>(now - w_.source.read_at()).count();
  if (w_.loop) status.command_latency_ms = w_.loop->recent_latency_ms();
  status.law_status = status_name(out.status);
  // What the robot is sent: the safety layer's output with a sink, else the law's twist.
  const Vector6d shown =
      w_.loop ? w_.loop->last_command().twist : (out.valid() ? robot : Vector6d::Zero().eval());
  const cv::Mat image =
      compose_live_view(frame, d, w_.controller.armed_detection(), shown, w_.config.limits, status);
  cv::imshow(kWindow, image);
  if (w_.screenshot && w_.screenshot->frame == i) {
    if (!cv::imwrite(w_.screenshot->file, image)) {
      throw Failure(fmt::format("--screenshot = {}: cannot write this image", w_.a.screenshot));
    }
    fmt::print("run: screenshot of frame {}: {}\n", i, w_.screenshot->file);
  }
  int key = cv::waitKey(1);
  if (const auto it = w_.keys.find(i); it != w_.keys.end()) key = it->second;
  if (key >= 0) handle_key(i, key & 0xff, d);
  if (!w_.source.stopped() && window_closed(kWindow)) {
    fmt::print("run: frame {}: quit (window closed)\n", i);
    w_.source.stop();
  }
}

/// Says on stderr when a live camera or stream stopped delivering frames before the run's end.
void warn_if_camera_lost(const StoppableSource& source, const RunArgs& a, int frames) {
  if (!source.live() || source.stopped() ||
      (a.detector.frames > 0 && frames >= a.detector.frames)) {
    return;
  }
  if (is_stream_spec(a.detector.input)) {
    fmt::print(stderr,
               "run: the stream was down longer than --max-outage {:g} s after {} frames: the "
               "sinks were halted\n",
               a.detector.capture.stream.max_outage_s, frames);
  } else {
    fmt::print(stderr,
               "run: the camera delivered no frame after {} (unplugged?): the sinks were "
               "halted\n",
               frames);
  }
}

/// The run's summary on stdout: frames, arming and the commands.
void print_run_summary(const RunArgs& a, const Config& config, const RunFrames& f) {
  fmt::print("run: {} frames, law {} (L at {}, {} depth), ", f.frames, enum_name(config.servo.law),
             enum_name(config.servo.interaction), enum_name(config.servo.depth));
  if (f.armed_at < 0 && a.no_auto_arm) {
    fmt::print(
        "never armed: --no-auto-arm left arming to the window's key a, and it did not arm\n");
  } else if (f.armed_at < 0) {
    fmt::print("never armed: no frame{} showed all four markers\n",
               a.arm_frame > 0 ? fmt::format(" from --arm-frame {} on", a.arm_frame) : "");
  } else {
    fmt::print("armed at frame {}{}; a command in {} frames ({:.1f} %)\n", f.armed_at,
               config.servo.arm_frames > 1
                   ? fmt::format(" (its pose averaged over {} frames with the whole board, "
                                 "servo.arm_frames: no command meanwhile)",
                                 config.servo.arm_frames)
                   : std::string(),
               f.valid, f.frames ? 100.0 * f.valid / f.frames : 0.0);
    fmt::print("run: no command: {} not armed, {} with fewer than three markers, {} singular\n",
               f.statuses[static_cast<std::size_t>(LawStatus::not_armed)],
               f.statuses[static_cast<std::size_t>(LawStatus::too_few_markers)],
               f.statuses[static_cast<std::size_t>(LawStatus::singular)]);
  }
  if (!a.csv.empty()) fmt::print("run: csv {}\n", a.csv);
}

/// Each sink's state at the end, and the control loop's sink errors and slow sends.
void print_sinks(const RunSinks& r, const std::optional<ControlLoop>& loop) {
  for (const auto& s : r.sinks) {
    if (const auto* melfa = dynamic_cast<const MelfaSink*>(s.get())) {
      const MelfaStatus status = melfa->status();
      fmt::print("run: sink {}\n", describe(status, s->name()));
      if (status.cycle_mismatch) fmt::print(stderr, "run: warning: {}\n", status.cycle_message);
    } else {
      fmt::print("run: sink {}\n", s->name());
    }
  }
  if (!loop) return;
  for (const std::string& e : loop->sink_errors()) fmt::print(stderr, "run: sink error: {}\n", e);
  for (const SlowSends& s : loop->slow_sends()) {
    fmt::print(stderr,
               "run: slow sink {}: {} sends over {:.0f} % of the {:.1f} ms period, the longest "
               "{:.1f} ms, {} commands superseded\n",
               s.sink, s.count, 100 * ControlLoop::kSlowSendFraction, 1000 * loop->period_s(),
               1000 * s.worst_s, s.superseded);
  }
}

/// The control loop's latencies: capture to the command out of the safety layer, and to each
/// sink's send() returning.
void print_latency(const std::optional<ControlLoop>& loop, bool scene_clock) {
  if (!loop) return;
  if (scene_clock) {
    fmt::print("run: latency: not measured, the control loop runs in the scene's time\n");
    return;
  }
  const LoopLatency l = loop->latency();
  std::string tick;
  if (l.submit_to_command.count > 0) {
    tick = fmt::format(", waiting for the tick: median {:.1f} ms", l.submit_to_command.median_ms);
  }
  fmt::print("run: latency capture->command: {} ({} superseded{})\n", latency_text(l.to_command),
             l.superseded, tick);
  for (const SinkLatency& s : l.sinks) {
    fmt::print("run: latency capture->sent {}: {}{}\n", s.sink, latency_text(s.to_sent),
               s.superseded > 0 ? fmt::format(" ({} superseded in the sink)", s.superseded) : "");
  }
}

/// The simulated arm's motion, and its tool path and plot when asked.
void report_sim_arm(const SimArmSink& sim, const RunArgs& a) {
  const std::vector<ToolPoseSample> path = sim.pose_log();
  if (!path.empty()) {
    const ToolPathSummary t = summarise_tool_path(path);
    fmt::print(
        "run: simulated arm: {} commands, tool moved ({:+.1f}, {:+.1f}, {:+.1f}) mm, "
        "{:.1f} mm travelled\n",
        sim.commands(), 1000 * t.moved.x(), 1000 * t.moved.y(), 1000 * t.moved.z(),
        1000 * sim.travelled_m());
  }
  if (!a.tool_csv.empty()) {
    for_flag("--tool-path", a.tool_csv, [&] { write_tool_path_csv(path, a.tool_csv); });
    fmt::print("run: tool path {}\n", a.tool_csv);
  }
  if (!a.tool_plot.empty()) {
    for_flag("--tool-plot", a.tool_plot, [&] {
      write_tool_path_plot(path, a.tool_plot, "Simulated RV-6S: tool centre from its start");
    });
    fmt::print("run: tool plot {}\n", a.tool_plot);
  }
}

/// `markerservo run`: the options checked, the input, the controller, the sinks behind the
/// control loop and the live window wired up, the frames run, and the summary printed.
/// Returns the exit code a signal asks for, 0 without one.
int run_run(const RunArgs& a) {
  const bool window = !a.headless;
  KeyScript keys;
  std::optional<ScreenshotSpec> screenshot;
  if (!a.keys.empty()) keys = parse_key_script(a.keys);
  if (!a.screenshot.empty()) screenshot = parse_screenshot_spec(a.screenshot);
  const std::optional<unsigned> enable_code = check_run_args(a, window, screenshot.has_value());
  DetectionSetup setup = open_detection(a.detector, "run");
  StoppableSource* source = make_stoppable(setup);
  if (window) open_window_or_headless(kWindow);
  const Config& config = setup.config;
  ServoController controller(config, nullptr);
  std::optional<TwistCsvWriter> csv;
  if (!a.csv.empty()) for_flag("--csv", a.csv, [&] { csv.emplace(a.csv); });

  // From here on SIGINT and SIGTERM stop in order: the watcher stops the control loop at
  // once (its last zero, the sinks' stop: MELFA's END, the spnav socket removed), whatever the
  // frame loop is doing, and the frame loop ends at its next frame.
  LoopStopper loop_stopper;
  StopOnSignal stop_signal([&](int sig) {
    fmt::print(stderr, "run: {}: stopping; the sinks get their last zero command\n",
               sig == SIGINT ? "SIGINT" : "SIGTERM");
    source->stop();
    loop_stopper.stop();
  });
  RunSinks sinks = open_sinks(a.sinks, config);
  std::optional<ControlLoop> loop;
  std::optional<EnablingDevice> device;  // after the loop: ends before it
  const bool scene_clock = runs_on_scene_clock(a);
  if (!sinks.sinks.empty()) {
    start_loop(config, sinks, scene_clock, loop);
    loop_stopper.set(&*loop);
    if (stop_signal.signal() != 0) loop->stop();  // a signal came before the loop was there
    hand_dead_man(a, window, enable_code, *loop, device);
  }
  // A camera or a stream paces itself: its next() waits for the next frame, and a stream's
  // rate is often a guess (FFmpeg says 25 for Motion JPEG over HTTP).
  const bool realtime = a.pace == "realtime" ||
                        (a.pace == "auto" && (loop.has_value() || window) && !setup.source->live());
  const double fps = setup.source->fps() > 0 ? setup.source->fps() : kDefaultFps;
  const RunWiring wiring{.a = a,
                         .config = config,
                         .controller = controller,
                         .source = *source,
                         .csv = csv,
                         .loop = loop,
                         .device = device,
                         .keys = keys,
                         .screenshot = screenshot,
                         .window = window,
                         .window_key = window && !a.enable && !enable_code,
                         .scene_clock = scene_clock,
                         .realtime = realtime,
                         .fps = fps};
  RunFrames run(wiring);
  (void)run_with_progress(
      setup, a.detector, "run",
      [&](int i, const cv::Mat& frame, const Detection& d) { run.on_frame(i, frame, d); });
  stop_signal.frames_done();
  device.reset();
  if (loop) loop->stop();
  loop_stopper.set(nullptr);  // a late signal must not reach the loop while it is destroyed
  if (window) cv::destroyAllWindows();
  warn_if_camera_lost(*source, a, run.frames);
  print_run_summary(a, config, run);
  print_sinks(sinks, loop);
  print_latency(loop, scene_clock);
  if (sinks.sim != nullptr) report_sim_arm(*sinks.sim, a);
  if (stop_signal.signal() != 0) {
    fmt::print(stderr, "run: stopped by {}\n",
               stop_signal.signal() == SIGINT ? "SIGINT" : "SIGTERM");
  }
  return stop_signal.exit_code();
}

}  // namespace

Action add_run(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* sub = app.add_subcommand(
      "run",
      "Run the controller: detect the board in every frame, arm on the first frame that shows "
      "all four markers (or from --arm-frame on, or with the window's key a), compute the twist of "
      "the board's "
      "displacement with the configured control law, and send it through the safety layer "
      "to the sinks.");
  add_detector_options(sub, args->detector, true);
  sub->add_flag("--headless", args->headless,
                "no window; without it the live view opens (docs/running.md, \"Live view\")");
  sub->add_flag("--no-auto-arm", args->no_auto_arm,
                "do not arm by itself at the first full frame; arm with the window's key a");
  sub->add_option("--keys", args->keys,
                  "test hook: key presses injected at frame numbers, \"a@10,space@20,q@50\"");
  sub->add_option("--screenshot", args->screenshot,
                  "write the window's image at a frame, FILE@N (e.g. view.png@30)");
  sub->add_option("--csv", args->csv,
                  "write frame,valid,vx,vy,vz,wx,wy,wz (the controller twist, camera axes, "
                  "before the axis map), status, markers, the displacement and the robot-axis "
                  "twist per frame");
  require_integer(
      sub->add_option("--arm-frame", args->arm_frame,
                      "arm at this frame, or the first after it with all four markers (default: "
                      "the first such frame)"),
      0);
  sub->add_option("--sink", args->sinks,
                  "send the safety-filtered twist here; repeat for several: " + sink_forms());
  sub->add_flag("--enable", args->enable,
                "hold the dead-man for the whole run, without an enabling device (for "
                "simulations and tests); without it, or --enable-device, or space held in the "
                "window, the sinks get zero commands");
  sub->add_option("--enable-device", args->enable_device,
                  "hold-to-run enabling device, an evdev device such as a USB foot pedal or a "
                  "gamepad (e.g. /dev/input/by-id/...-event-kbd): motion only while its "
                  "--enable-key is held; grabbed for the run");
  sub->add_option("--enable-key", args->enable_key,
                  "the enabling device's key or button, its code name: KEY_B, BTN_TRIGGER, "
                  "BTN_SOUTH ... (evtest shows them)");
  sub->add_option("--pace", args->pace,
                  "realtime: frames at the source's rate; fast: as fast as possible; auto: "
                  "realtime with a sink or the window, but fast for a camera or a stream, "
                  "which pace themselves")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "realtime", "fast"}));
  sub->add_option("--tool-path", args->tool_csv, "with --sink sim: write the tool path CSV");
  sub->add_option("--tool-plot", args->tool_plot, "with --sink sim: plot the tool path (PNG)");
  return [args] { return run_run(*args); };
}

}  // namespace markerservo::cli
