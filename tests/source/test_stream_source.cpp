#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <mutex>
#include <opencv2/videoio.hpp>
#include <string>
#include <thread>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/safety/control_loop.hpp"
#include "markerservo/source/frame_source.hpp"
#include "markerservo/source/stream_source.hpp"
#include "support/mjpeg_server.hpp"
#include "support/recording_sink.hpp"

namespace markerservo {
namespace {

using test::FrameNumberCode;
using test::MjpegServer;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;
using StreamClock = std::chrono::steady_clock;

double seconds_between(StreamClock::time_point a, StreamClock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// Messages a stream reports, collected across its reader's thread.
class StreamReports {
 public:
  StreamOptions options(double read_timeout_s = 1.0) {
    StreamOptions o;
    o.open_timeout_s = 2.0;
    o.read_timeout_s = read_timeout_s;
    o.backoff_first_s = 0.1;
    o.backoff_max_s = 0.4;
    o.report = [this](const std::string& m) {
      const std::lock_guard lock(mutex_);
      messages_.push_back(m);
    };
    return o;
  }
  /// Opens `spec` with options() reporting here.
  [[nodiscard]] std::unique_ptr<FrameSource> open(const std::string& spec) {
    CaptureOptions capture;
    capture.stream = options();
    return open_source(spec, capture);
  }
  [[nodiscard]] std::string all() const {
    const std::lock_guard lock(mutex_);
    std::string text;
    for (const std::string& m : messages_) text += m + "\n";
    return text;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

/// A frame handed out: the number it shows and when next() returned it.
struct HandedFrame {
  int number;
  StreamClock::time_point at;
  StreamClock::time_point captured;
};

/// Reads a source on a thread of its own until it ends, keeping what it handed out; each
/// frame goes to `on_frame` first (e.g. a control loop's submit).
class StreamConsumer {
 public:
  explicit StreamConsumer(FrameSource& source,
                          std::function<void(const FrameSource&)> on_frame = {})
      : thread_([this, &source, on_frame] {
          while (std::optional<cv::Mat> frame = source.next()) {
            if (on_frame) on_frame(source);
            const std::lock_guard lock(mutex_);
            frames_.push_back(
                {FrameNumberCode::read(*frame), StreamClock::now(), source.capture_time()});
          }
        }) {}
  ~StreamConsumer() { join(); }
  StreamConsumer(const StreamConsumer&) = delete;
  StreamConsumer& operator=(const StreamConsumer&) = delete;

  void join() {
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] std::vector<HandedFrame> frames() const {
    const std::lock_guard lock(mutex_);
    return frames_;
  }
  /// Waits up to `timeout` until `done(frames)` holds; true when it does.
  template <class Done>
  bool wait_until(Done done, std::chrono::milliseconds timeout) const {
    const auto until = StreamClock::now() + timeout;
    while (StreamClock::now() < until) {
      if (done(frames())) return true;
      std::this_thread::sleep_for(5ms);
    }
    return done(frames());
  }

 private:
  mutable std::mutex mutex_;
  std::vector<HandedFrame> frames_;
  std::thread thread_;
};

/// A loopback port that nothing listens on (bound once, then closed).
int closed_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  ::bind(s, reinterpret_cast<sockaddr*>(&address), sizeof address);
  socklen_t length = sizeof address;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(s);
  return ntohs(address.sin_port);
}

std::string stream_error(const std::string& spec, const StreamOptions& options,
                         ErrorKind* kind = nullptr) {
  try {
    CaptureOptions capture;
    capture.stream = options;
    (void)open_source(spec, capture);
  } catch (const Error& e) {
    if (kind != nullptr) *kind = e.kind();
    return e.what();
  }
  return "no error";
}

TEST(StreamSpec, NamesNetworkStreamsAndPipelines) {
  for (const char* spec : {"rtsp://cam/live", "rtsps://cam/live", "http://10.0.0.5/video.mjpg",
                           "https://cam/mjpg", "gst:videotestsrc ! appsink"}) {
    EXPECT_TRUE(is_stream_spec(spec)) << spec;
  }
  for (const char* spec : {"clip.avi", "0", "/dev/video0", "synth:axes", "ftp://cam/x", "gst"}) {
    EXPECT_FALSE(is_stream_spec(spec)) << spec;
  }
}

TEST(StreamSpec, PasswordsAreHidden) {
  EXPECT_EQ(hide_passwords("rtsp://admin:s3cret@10.0.0.5:554/live?x=1"),
            "rtsp://admin:***@10.0.0.5:554/live?x=1");
  EXPECT_EQ(hide_passwords("http://user:p@ss@cam/video.mjpg"), "http://user:***@cam/video.mjpg");
  EXPECT_EQ(hide_passwords("http://cam:8080/video.mjpg"), "http://cam:8080/video.mjpg");
  EXPECT_EQ(hide_passwords("http://user@cam/x"), "http://user@cam/x");
  EXPECT_EQ(hide_passwords("gst:rtspsrc location=rtsp://a:b@cam/x user-id=a user-pw=b ! "
                           "decodebin ! appsink"),
            "gst:rtspsrc location=rtsp://a:***@cam/x user-id=a user-pw=*** ! decodebin ! appsink");
}

TEST(StreamSpec, ReconnectionWaitsDoubleUpToTheirCap) {
  const std::vector<double> expected{0.25, 0.5, 1, 2, 4, 4, 4};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_DOUBLE_EQ(reconnect_delay_s(static_cast<int>(i) + 1, 0.25, 4), expected[i]) << i;
  }
  EXPECT_DOUBLE_EQ(reconnect_delay_s(1000, 0.25, 4), 4);
}

TEST(StreamSource, MjpegFramesArriveInOrderNoneTwiceAndFresh) {
  MjpegServer server({});
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(server.url());
  EXPECT_TRUE(source->live());
  EXPECT_FALSE(source->frame_count().has_value());
  EXPECT_EQ(source->size(), cv::Size(160, 120));
  EXPECT_THAT(source->description(), HasSubstr(server.url()));
  EXPECT_THAT(source->description(), HasSubstr("FFmpeg"));
  int last = -1;
  for (int i = 0; i < 30; ++i) {
    std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value());
    const auto now = StreamClock::now();
    ASSERT_EQ(frame->type(), CV_8UC3);
    const int number = FrameNumberCode::read(*frame);
    EXPECT_GT(number, last) << "frame " << i;
    EXPECT_LE(number, server.last_number().value_or(-1));
    EXPECT_LE(source->capture_time(), now);
    last = number;
  }
  EXPECT_EQ(reports.all(), "");
}

TEST(StreamSource, ASlowConsumerGetsTheNewestFrameNotABacklog) {
  MjpegServer server({});  // 50 frames a second
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(server.url());
  int last = -1;
  for (int i = 0; i < 8; ++i) {
    std::this_thread::sleep_for(100ms);  // a consumer at 10 frames a second
    std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value());
    const int number = FrameNumberCode::read(*frame);
    const int newest = server.last_number().value_or(-1);
    // The newest frame sent, or the one before it while the newest is still on its way.
    EXPECT_GE(number, newest - 2) << "frame " << i << " is behind the stream";
    EXPECT_GT(number, last);
    EXPECT_LT(seconds_between(source->capture_time(), StreamClock::now()), 0.1);
    last = number;
  }
}

TEST(StreamSource, AServerThatStopsIsReconnectedAndOnlyNewFramesComeAfterIt) {
  auto server = std::make_unique<MjpegServer>(MjpegServer::Options{});
  const int port = server->port();
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(server->url());
  StreamConsumer consumer(*source);
  ASSERT_TRUE(consumer.wait_until([](const auto& f) { return f.size() >= 10; }, 3000ms));
  const auto stopped = StreamClock::now();
  server.reset();
  std::this_thread::sleep_for(800ms);  // the outage
  const auto restarted = StreamClock::now();
  MjpegServer::Options again;
  again.port = port;
  again.first_number = 1000;
  server = std::make_unique<MjpegServer>(again);
  ASSERT_TRUE(consumer.wait_until(
      [](const auto& f) {
        return std::count_if(f.begin(), f.end(), [](const auto& x) { return x.number >= 1000; }) >=
               10;
      },
      5000ms))
      << reports.all();
  source->interrupt();
  consumer.join();

  const std::vector<HandedFrame> frames = consumer.frames();
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_GT(frames[i].number, frames[i - 1].number) << "frame " << i << " repeated or replayed";
  }
  for (const HandedFrame& f : frames) {
    if (f.number < 1000) {
      // The last frames of the first server, sent at the latest as it stopped (slack for its
      // last period and a loaded machine).
      EXPECT_LE(f.captured, stopped + 150ms);
    } else {
      EXPECT_GE(f.captured, restarted);
    }
    // During the outage nothing is handed out.
    EXPECT_FALSE(f.at > stopped + 200ms && f.at < restarted)
        << "frame " << f.number << " handed out " << seconds_between(stopped, f.at)
        << " s into the outage";
  }
  const std::string said = reports.all();
  EXPECT_THAT(said, HasSubstr(server->url() + ": dropped (the stream ended); reconnecting in "
                                              "0.1 s"));
  EXPECT_THAT(said, HasSubstr("reconnection attempt 1 failed"));
  EXPECT_THAT(said, HasSubstr("reconnected after"));
}

// A consumer that does not ask during the outage (a slow detector) gets a frame of the new
// connection next, not the one that was waiting when the stream dropped.
TEST(StreamSource, AFrameFromBeforeADropIsNeverHandedOutAfterIt) {
  auto server = std::make_unique<MjpegServer>(MjpegServer::Options{});
  const int port = server->port();
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(server->url());
  ASSERT_TRUE(source->next().has_value());
  std::this_thread::sleep_for(100ms);  // newer frames arrive, one waits
  server.reset();
  const auto stopped = StreamClock::now();
  while (reports.all().find("dropped") == std::string::npos && StreamClock::now() - stopped < 3s) {
    std::this_thread::sleep_for(5ms);
  }
  ASSERT_THAT(reports.all(), HasSubstr("dropped"));
  MjpegServer::Options again;
  again.port = port;
  again.first_number = 1000;
  server = std::make_unique<MjpegServer>(again);
  const std::optional<cv::Mat> frame = source->next();
  ASSERT_TRUE(frame.has_value());
  EXPECT_GE(FrameNumberCode::read(*frame), 1000);
}

TEST(StreamSource, TheWatchdogHaltsTheRobotWhileTheStreamIsDown) {
  auto server = std::make_unique<MjpegServer>(MjpegServer::Options{});
  const int port = server->port();
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(server->url());
  test::RecordingSink sink;
  const LimitsSettings limits;
  ControlLoop loop(limits, {sink}, 100.0);
  loop.set_enabled(true);
  Vector6d twist = Vector6d::Zero();
  twist[0] = 0.05;
  StreamConsumer consumer(*source,
                          [&](const FrameSource& s) { loop.submit(twist, s.capture_time()); });
  ASSERT_TRUE(consumer.wait_until([](const auto& f) { return f.size() >= 15; }, 3000ms));
  const auto stopped = StreamClock::now();
  server.reset();
  std::this_thread::sleep_for(600ms);
  const HaltReason mid_outage = loop.halt_reason();
  std::this_thread::sleep_for(200ms);
  const auto restarted = StreamClock::now();
  MjpegServer::Options again;
  again.port = port;
  again.first_number = 1000;
  server = std::make_unique<MjpegServer>(again);
  ASSERT_TRUE(consumer.wait_until(
      [](const auto& f) { return !f.empty() && f.back().number >= 1000 + 20; }, 5000ms))
      << reports.all();
  source->interrupt();
  consumer.join();
  loop.stop();

  EXPECT_EQ(mid_outage, HaltReason::watchdog);
  const std::vector<test::RecordingSink::Entry> e = sink.entries();
  // The watchdog halts within limits.watchdog_ms plus a period of the last frame, which
  // arrived before the server stopped; slack for a loaded machine.
  const auto halted_by =
      stopped + std::chrono::milliseconds(static_cast<int>(limits.watchdog_ms)) + 10ms + 200ms;
  int during = 0;
  for (const auto& x : e) {
    if (x.received > halted_by && x.received < restarted) {
      ++during;
      EXPECT_FALSE(x.command.valid) << seconds_between(stopped, x.received) << " s after the stop";
      EXPECT_TRUE(x.command.twist.isZero());
    }
  }
  EXPECT_GT(during, 30);  // the loop kept ticking through the outage
  EXPECT_TRUE(std::any_of(e.begin(), e.end(), [&](const auto& x) {
    return x.command.valid && x.command.twist[0] > 0 && x.received < stopped;
  }));
  EXPECT_TRUE(std::any_of(e.begin(), e.end(), [&](const auto& x) {
    return x.command.valid && x.command.twist[0] > 0 && x.received > restarted;
  }));
}

TEST(StreamSource, AServerThatGoesSilentIsADropAfterTheReadTimeout) {
  MjpegServer::Options o;
  o.stop_after = 5;
  o.hang_after = true;  // the connection stays open, nothing more comes
  MjpegServer server(o);
  StreamReports reports;
  CaptureOptions capture;
  capture.stream = reports.options(0.5);
  capture.stream.max_outage_s = 0.8;
  const std::unique_ptr<FrameSource> source = open_source(server.url(), capture);
  const auto start = StreamClock::now();
  int handed = 0;
  while (source->next()) ++handed;
  const double took = seconds_between(start, StreamClock::now());
  EXPECT_GE(handed, 1);
  EXPECT_LE(handed, 5);
  // 5 frames (0.1 s), the read timeout (0.5 s), the outage allowed (0.8 s), then the end.
  EXPECT_GE(took, 1.2);
  EXPECT_LT(took, 3.5);
  const std::string said = reports.all();
  EXPECT_THAT(said, HasSubstr("dropped (no frame for 0."));
  EXPECT_THAT(said, HasSubstr("the most allowed (0.8 s): the stream ends"));
  EXPECT_FALSE(source->next().has_value());
}

TEST(StreamSource, AServerThatAcceptsButNeverSendsFailsAtOpenWithinItsTimeout) {
  MjpegServer::Options o;
  o.mode = MjpegServer::Mode::stall;
  MjpegServer server(o);
  StreamOptions options;
  options.open_timeout_s = 0.5;
  const auto start = StreamClock::now();
  ErrorKind kind = ErrorKind::usage;
  const std::string message = stream_error(server.url(), options, &kind);
  EXPECT_LT(seconds_between(start, StreamClock::now()), 2.5);
  EXPECT_EQ(message, server.url() +
                         ": cannot open this stream through FFmpeg within 0.5 s (is the address "
                         "right, is the camera on and reachable, does it serve a video FFmpeg "
                         "reads?)");
  EXPECT_EQ(kind, ErrorKind::failure);
}

TEST(StreamSource, InterruptEndsANextThatWaitsThroughAnOutage) {
  MjpegServer::Options o;
  o.stop_after = 3;
  o.hang_after = true;
  MjpegServer server(o);
  StreamReports reports;
  CaptureOptions capture;
  capture.stream = reports.options(0.5);
  std::unique_ptr<FrameSource> source = open_source(server.url(), capture);
  for (;;) {  // up to the last frame the server sends, number 2
    const std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value());
    if (FrameNumberCode::read(*frame) >= 2) break;
  }
  std::atomic<bool> ended{false};
  std::thread waiting([&] {
    while (source->next()) {
    }
    ended = true;
  });
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(ended.load());  // the outage: next() waits
  const auto asked = StreamClock::now();
  source->interrupt();
  waiting.join();
  EXPECT_LT(seconds_between(asked, StreamClock::now()), 0.2);
  source.reset();  // the reader ends within its read timeout
  EXPECT_LT(seconds_between(asked, StreamClock::now()), 1.5);
}

TEST(StreamSource, AClosedPortIsAClearErrorAtOpen) {
  const std::string url = "http://127.0.0.1:" + std::to_string(closed_port()) + "/video.mjpg";
  ErrorKind kind = ErrorKind::usage;
  EXPECT_THAT(stream_error(url, {}, &kind),
              HasSubstr(url + ": cannot open this stream through FFmpeg within 5 s"));
  EXPECT_EQ(kind, ErrorKind::failure);
  const std::string secret =
      "rtsp://admin:s3cret@127.0.0.1:" + std::to_string(closed_port()) + "/live";
  const std::string message = stream_error(secret, {});
  EXPECT_THAT(message, HasSubstr("rtsp://admin:***@127.0.0.1:"));
  EXPECT_THAT(message, Not(HasSubstr("s3cret")));
}

TEST(StreamSource, GarbageInsteadOfMjpegIsAClearError) {
  MjpegServer::Options o;
  o.mode = MjpegServer::Mode::garbage;
  MjpegServer server(o);
  EXPECT_THAT(stream_error(server.url(), {}),
              HasSubstr(server.url() + ": cannot open this stream through FFmpeg"));
}

TEST(StreamSource, ARecordedVideoServedOverHttpIsAnErrorNotAStream) {
  std::vector<unsigned char> avi;
  {
    const std::string path =
        ::testing::TempDir() + "stream_clip_" + std::to_string(::getpid()) + ".avi";
    {
      cv::VideoWriter writer(path, cv::CAP_OPENCV_MJPEG,
                             cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {160, 120});
      ASSERT_TRUE(writer.isOpened());
      for (int i = 0; i < 10; ++i) writer.write(FrameNumberCode::draw(i));
    }
    std::ifstream in(path, std::ios::binary);
    avi.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    std::remove(path.c_str());
  }
  MjpegServer::Options o;
  o.mode = MjpegServer::Mode::file;
  o.body.assign(avi.begin(), avi.end());
  MjpegServer server(o);
  ErrorKind kind = ErrorKind::failure;
  EXPECT_EQ(stream_error(server.url(), {}, &kind),
            server.url() +
                ": a recorded video of 10 frames, not a live stream: download it and give the "
                "file");
  EXPECT_EQ(kind, ErrorKind::usage);
}

TEST(StreamSource, BadOptionsAreErrorsNamingThem) {
  StreamOptions o;
  o.read_timeout_s = 0;
  EXPECT_EQ(stream_error("http://127.0.0.1:1/x", o),
            "http://127.0.0.1:1/x: stream option read_timeout_s = 0: must be a number > 0");
  o = {};
  o.backoff_max_s = 0.1;
  EXPECT_EQ(stream_error("http://127.0.0.1:1/x", o),
            "http://127.0.0.1:1/x: stream option backoff_max_s = 0.1: must be >= "
            "backoff_first_s (0.25)");
  o = {};
  o.max_outage_s = -1;
  EXPECT_THAT(stream_error("http://127.0.0.1:1/x", o), HasSubstr("max_outage_s = -1"));
}

TEST(StreamSource, AGstreamerPipelineGetsItsAppsinkAndIsRestartedWhenItEnds) {
  StreamReports reports;
  const std::unique_ptr<FrameSource> source = reports.open(
      "gst:videotestsrc is-live=true num-buffers=6 ! "
      "video/x-raw,width=96,height=64,framerate=50/1");
  EXPECT_TRUE(source->live());
  EXPECT_EQ(source->size(), cv::Size(96, 64));
  EXPECT_THAT(source->description(), HasSubstr("GStreamer"));
  // 6 frames, the end, a restart after 0.1 s, 6 more.
  int frames = 0;
  const auto start = StreamClock::now();
  while (frames < 9 && seconds_between(start, StreamClock::now()) < 5) {
    std::optional<cv::Mat> frame = source->next();
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->type(), CV_8UC3);
    EXPECT_EQ(frame->size(), cv::Size(96, 64));
    ++frames;
  }
  EXPECT_EQ(frames, 9);
  const std::string said = reports.all();
  EXPECT_THAT(said, HasSubstr("dropped (the stream ended)"));
  EXPECT_THAT(said, HasSubstr("reconnected after"));
}

TEST(StreamSource, AGstreamerPipelineThatCannotStartIsAClearError) {
  ErrorKind kind = ErrorKind::usage;
  EXPECT_EQ(stream_error("gst:videotestsrc ! nosuchfilter ! appsink", {}, &kind),
            "gst:videotestsrc ! nosuchfilter ! appsink: cannot start this GStreamer pipeline (is "
            "every element "
            "installed? gst-inspect-1.0 lists them, gst-launch-1.0 tries a pipeline)");
  EXPECT_EQ(kind, ErrorKind::failure);
  EXPECT_EQ(stream_error("gst:  ", {}),
            "gst:  : an empty pipeline; e.g. gst:videotestsrc ! videoconvert ! appsink");
}

}  // namespace
}  // namespace markerservo
