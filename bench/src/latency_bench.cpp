#include "markerservo/bench/latency_bench.hpp"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include "markerservo/bench/contender.hpp"
#include "markerservo/bench/harness.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/sinks/udp_sink.hpp"
#include "markerservo/source/frame_source.hpp"

namespace markerservo::bench {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

void check_options(const LatencyBenchOptions& o) {
  if (o.rates_fps.empty()) throw Error("--rates: give at least one frame rate");
  for (const double fps : o.rates_fps) {
    if (!std::isfinite(fps) || fps <= 0 || fps > 1000) {
      throw Error(fmt::format("--rates: {} fps: must be a number in (0, 1000]", fps));
    }
  }
  if (!std::isfinite(o.seconds) || o.seconds <= 0 || o.seconds > 86400) {
    throw Error(fmt::format("--seconds = {}: must be a number in (0, 86400]", o.seconds));
  }
}

/// A clip played back and forth in real time: frame i is handed out when it is due,
/// start + i / fps (at once when the caller is late), and its capture time is that due time,
/// as a camera's frame is captured when it is due whether or not the pipeline is ready.
class PacedSource final : public FrameSource {
 public:
  PacedSource(const std::vector<cv::Mat>& clip, double fps) : clip_(clip), fps_(fps) {}
  std::optional<cv::Mat> next() override {
    if (index_ == 0) start_ = Clock::now();
    due_ = start_ + std::chrono::duration_cast<Clock::duration>(
                        std::chrono::duration<double>(static_cast<double>(index_) / fps_));
    std::this_thread::sleep_until(due_);
    // Back and forth, so that the motion stays continuous and tracking keeps working.
    const auto n = static_cast<std::int64_t>(clip_.size());
    const std::int64_t period = 2 * (n - 1);
    const std::int64_t k = index_ % period;
    ++index_;
    return clip_[static_cast<std::size_t>(k < n ? k : period - k)];
  }
  double fps() const override { return fps_; }
  cv::Size size() const override { return clip_.front().size(); }
  std::string description() const override { return "paced synthetic clip"; }
  std::optional<int> frame_count() const override { return std::nullopt; }
  Clock::time_point capture_time() const override { return due_; }
  bool live() const override { return true; }

 private:
  const std::vector<cv::Mat>& clip_;
  double fps_;
  Clock::time_point start_{};  // when frame 0 was asked for
  Clock::time_point due_{};
  std::int64_t index_ = 0;
};

/// A UDP socket on a free loopback port, read by a thread of its own until destroyed, so
/// that the sink's datagrams take the path of a listening receiver.
class LoopbackReceiver {
 public:
  LoopbackReceiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    const timeval timeout{0, 50000};  // the thread looks at stop_ every 50 ms
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0 ||
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout) != 0) {
      const std::string why = std::strerror(errno);
      if (fd_ >= 0) ::close(fd_);
      throw Failure("bench --latency: cannot open a loopback UDP receiver: " + why);
    }
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] {
      std::array<char, 2048> buffer{};
      while (!stop_.load()) {
        if (::recv(fd_, buffer.data(), buffer.size(), 0) > 0) received_.fetch_add(1);
      }
    });
  }
  ~LoopbackReceiver() {
    stop_.store(true);
    thread_.join();
    ::close(fd_);
  }
  LoopbackReceiver(const LoopbackReceiver&) = delete;
  LoopbackReceiver& operator=(const LoopbackReceiver&) = delete;
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::uint64_t received() const { return received_.load(); }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> received_{0};
  std::thread thread_;
};

/// Times each send() of another sink.
class TimedSink final : public Sink {
 public:
  explicit TimedSink(Sink& inner) : inner_(inner) {}
  [[nodiscard]] std::string name() const override { return inner_.name(); }
  void send(const TwistCommand& command) override {
    const auto start = Clock::now();
    inner_.send(command);
    const double ms = ms_between(start, Clock::now());
    const std::lock_guard lock(mutex_);
    sends_.add(ms);
  }
  void stop() override { inner_.stop(); }
  [[nodiscard]] LatencySummary sends() const {
    const std::lock_guard lock(mutex_);
    return sends_.summary();
  }

 private:
  Sink& inner_;
  mutable std::mutex mutex_;
  LatencyStats sends_;
};

LatencyRateResult run_rate(const Config& config, const CameraModel& camera,
                           const std::vector<cv::Mat>& clip, double fps, double seconds,
                           LoopbackReceiver& receiver,
                           const std::function<void(const LatencyBenchProgress&)>& progress) {
  UdpSinkSettings udp;
  udp.host = "127.0.0.1";
  udp.port = receiver.port();
  UdpSink sink(udp);
  TimedSink timed(sink);
  const std::unique_ptr<Detector> detector =
      make_detector(config.board, camera, {"fast", true, config.detector});
  ServoController controller(config, nullptr);
  PacedSource source(clip, fps);
  LatencyStats frame_wait, detection, control_law;
  LatencyRateResult r;
  r.fps = fps;
  const std::uint64_t received_before = receiver.received();
  const auto frames = static_cast<std::uint64_t>(std::llround(seconds * fps));
  {
    ControlLoop loop(config.limits, {timed}, config.robot.rate_hz);
    loop.set_enabled(true);  // a loopback socket, no robot: the commands move
    int told = -1;
    for (std::uint64_t i = 0; i < frames; ++i) {
      const std::optional<cv::Mat> frame = source.next();
      const auto handed = Clock::now();
      const Detection d = detector->detect(*frame);
      const auto detected = Clock::now();
      if (!controller.armed() && !controller.arming()) (void)controller.arm(d);
      const ServoOutput out = controller.update(d);
      const Vector6d robot = controller.to_robot(out.twist);
      const auto computed = Clock::now();
      loop.submit(out.valid() ? std::optional<Vector6d>(robot) : std::nullopt,
                  source.capture_time());
      frame_wait.add(std::max(0.0, ms_between(source.capture_time(), handed)));
      detection.add(ms_between(handed, detected));
      control_law.add(ms_between(detected, computed));
      ++r.frames;
      r.armed_frames += controller.armed() ? 1 : 0;
      r.commands += out.valid() ? 1 : 0;
      const int second = static_cast<int>(static_cast<double>(i + 1) / fps);
      if (progress && second != told) {
        told = second;
        progress({"run", fps, second, static_cast<int>(std::ceil(seconds))});
      }
    }
    // Until the next frame would be due, as a run goes on: the last frame gets its tick.
    std::this_thread::sleep_until(
        source.capture_time() +
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps)));
    loop.stop();
    const LoopLatency l = loop.latency();
    r.to_command = l.to_command;
    r.tick_wait = l.submit_to_command;
    r.superseded = l.superseded;
    r.to_sent = l.sinks.front().to_sent;
  }
  r.frame_wait = frame_wait.summary();
  r.detection = detection.summary();
  r.control_law = control_law.summary();
  r.send = timed.sends();
  // The receiver's thread reads within its 50 ms timeout; give it the last datagrams.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  r.received = receiver.received() - received_before;
  return r;
}

}  // namespace

LatencyBenchReport run_latency_bench(
    const Config& config, const LatencyBenchOptions& options,
    const std::function<void(const LatencyBenchProgress&)>& progress) {
  check_options(options);
  LatencyBenchReport report;
  report.cpu = cpu_model();
  report.options = options;
  report.control_hz = config.robot.rate_hz;
  report.opencv_threads = cv::getNumThreads();

  Config at_size = config;
  at_size.camera = camera_at_size(config.camera, options.size.width, options.size.height);
  FrameSetOptions set_options;
  set_options.scenario = options.scenario;
  set_options.lighting = options.lighting;
  set_options.frames = options.clip_frames;
  set_options.clip_length = options.clip_frames;  // one clip of consecutive frames
  set_options.supersample = options.supersample;
  const FrameSet set = render_frame_set(at_size, at_size.camera, set_options, [&](int d, int t) {
    if (progress) progress({"render", 0, d, t});
  });

  LoopbackReceiver receiver;
  report.sink = fmt::format("udp:127.0.0.1:{}", receiver.port());
  for (const double fps : options.rates_fps) {
    report.rates.push_back(
        run_rate(at_size, at_size.camera, set.frames, fps, options.seconds, receiver, progress));
  }
  return report;
}

}  // namespace markerservo::bench
