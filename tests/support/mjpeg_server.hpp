#pragma once
// A Motion JPEG server over HTTP on loopback, for the tests of network sources: what an IP
// camera's "video.mjpg" URL serves (multipart/x-mixed-replace, one JPEG a part), with each
// frame's number drawn into the image, so that a reader can tell which frames it got.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace markerservo::test {

/// Frame numbers as a row of black and white blocks, one per bit, which survive JPEG.
struct FrameNumberCode {
  static constexpr int kBits = 16;
  static constexpr int kBlock = 10;  ///< a bit's square [px]

  /// A frame of `size` (at least kBits * kBlock wide) showing `number`.
  static cv::Mat draw(int number, cv::Size size = {kBits * kBlock, 120}) {
    cv::Mat image(size, CV_8UC3, cv::Scalar(90, 120, 150));
    for (int b = 0; b < kBits; ++b) {
      const bool one = ((number >> b) & 1) != 0;
      cv::rectangle(image, cv::Rect(b * kBlock, 0, kBlock, kBlock),
                    one ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 0, 0), cv::FILLED);
    }
    return image;
  }

  /// The number `image` shows, read at the centres of the blocks.
  static int read(const cv::Mat& image) {
    int number = 0;
    for (int b = 0; b < kBits; ++b) {
      const cv::Vec3b p = image.at<cv::Vec3b>(kBlock / 2, b * kBlock + kBlock / 2);
      if (p[0] + p[1] + p[2] > 3 * 128) number |= 1 << b;
    }
    return number;
  }
};

/// An HTTP server on 127.0.0.1 answering every request on its own thread, one client at a
/// time, until it is destroyed (which closes the listening socket and the connection).
class MjpegServer {
 public:
  enum class Mode {
    mjpeg,    ///< multipart/x-mixed-replace JPEG frames at `fps`
    stall,    ///< accepts and reads the request, then sends nothing
    garbage,  ///< an HTTP 200 whose body is text, not a video
    file,     ///< an HTTP 200 whose body is `body`, a recorded video
  };

  struct Options {
    Mode mode = Mode::mjpeg;
    int port = 0;             ///< 0: any free port (see port())
    int first_number = 0;     ///< the number of the first frame served
    double fps = 50;          ///< frames a second [1/s]
    int stop_after = -1;      ///< frames to serve on a connection; -1: no end
    bool hang_after = false;  ///< after stop_after frames, hold the connection open, silent
    cv::Size size{160, 120};  ///< frame size [px]
    /// When set, frame n is jpegs[n % size] (footage) instead of its number drawn.
    std::shared_ptr<const std::vector<std::vector<unsigned char>>> jpegs;
    std::string body;  ///< Mode::file: the file's bytes
  };

  explicit MjpegServer(const Options& options)
      : options_(options), next_number_(options.first_number) {
    // Close-on-exec: a program the test starts must not hold the port open after the test
    // closes it.
    listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listener_ < 0) throw std::runtime_error("MjpegServer: socket() failed");
    const int yes = 1;
    ::setsockopt(listener_, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = htons(static_cast<std::uint16_t>(options.port));
    if (::bind(listener_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0 ||
        ::listen(listener_, 4) != 0) {
      ::close(listener_);
      throw std::runtime_error("MjpegServer: cannot listen on port " +
                               std::to_string(options.port));
    }
    socklen_t length = sizeof address;
    ::getsockname(listener_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { serve(); });
  }

  ~MjpegServer() {
    stopping_ = true;
    thread_.join();
    ::close(listener_);
  }

  MjpegServer(const MjpegServer&) = delete;
  MjpegServer& operator=(const MjpegServer&) = delete;

  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] std::string url() const {
    return "http://127.0.0.1:" + std::to_string(port_) + "/video.mjpg";
  }
  /// Frames sent so far, on every connection.
  [[nodiscard]] int frames_sent() const { return frames_sent_.load(); }
  /// Connections accepted so far.
  [[nodiscard]] int connections() const { return connections_.load(); }
  /// The number of the last frame the server began to send; nullopt before the first.
  [[nodiscard]] std::optional<int> last_number() const {
    const std::lock_guard lock(mutex_);
    return last_number_;
  }

 private:
  void serve() {
    while (!stopping_) {
      pollfd p{listener_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const int client = ::accept4(listener_, nullptr, nullptr, SOCK_CLOEXEC);
      if (client < 0) continue;
      ++connections_;
      if (read_request(client)) answer(client);
      ::close(client);
    }
  }

  // Reads up to the blank line that ends the request's head; false when the client leaves.
  bool read_request(int client) {
    std::string head;
    char buffer[1024];
    while (!stopping_ && head.find("\r\n\r\n") == std::string::npos) {
      pollfd p{client, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::recv(client, buffer, sizeof buffer, 0);
      if (n <= 0) return false;
      head.append(buffer, static_cast<std::size_t>(n));
    }
    return !stopping_;
  }

  bool send_all(int client, const void* data, std::size_t size) {
    const char* at = static_cast<const char*>(data);
    while (size > 0) {
      const ssize_t n = ::send(client, at, size, MSG_NOSIGNAL);
      if (n <= 0) return false;
      at += n;
      size -= static_cast<std::size_t>(n);
    }
    return true;
  }
  bool send_text(int client, const std::string& text) {
    return send_all(client, text.data(), text.size());
  }

  void answer(int client) {
    using Clock = std::chrono::steady_clock;
    if (options_.mode == Mode::stall) {
      while (!stopping_) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      return;
    }
    if (options_.mode == Mode::file) {
      (void)send_text(client,
                      "HTTP/1.0 200 OK\r\nContent-Type: video/x-msvideo\r\nContent-Length: " +
                          std::to_string(options_.body.size()) + "\r\n\r\n" + options_.body);
      return;
    }
    if (options_.mode == Mode::garbage) {
      std::string body;
      for (int i = 0; i < 2000; ++i) body += "this is no video, only words. ";
      (void)send_text(client,
                      "HTTP/1.0 200 OK\r\nContent-Type: application/octet-stream\r\n\r\n" + body);
      return;
    }
    if (!send_text(client,
                   "HTTP/1.0 200 OK\r\nCache-Control: no-cache\r\nConnection: close\r\n"
                   "Content-Type: multipart/x-mixed-replace; boundary=frame\r\n\r\n")) {
      return;
    }
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / options_.fps));
    Clock::time_point due = Clock::now();
    for (int sent = 0; !stopping_ && sent != options_.stop_after; ++sent) {
      std::this_thread::sleep_until(due);
      due += period;
      const int number = next_number_++;
      std::vector<unsigned char> drawn;
      if (!options_.jpegs) {
        cv::imencode(".jpg", FrameNumberCode::draw(number, options_.size), drawn,
                     {cv::IMWRITE_JPEG_QUALITY, 90});
      }
      const std::vector<unsigned char>& jpeg =
          options_.jpegs
              ? (*options_.jpegs)[static_cast<std::size_t>(number) % options_.jpegs->size()]
              : drawn;
      {
        // Before the bytes go out: a reader may decode the frame before send() returns.
        const std::lock_guard lock(mutex_);
        last_number_ = number;
      }
      const std::string part =
          "--frame\r\nContent-Type: image/jpeg\r\nContent-Length: " + std::to_string(jpeg.size()) +
          "\r\n\r\n";
      if (!send_text(client, part) || !send_all(client, jpeg.data(), jpeg.size()) ||
          !send_text(client, "\r\n")) {
        return;
      }
      ++frames_sent_;
    }
    while (options_.hang_after && !stopping_)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }

  Options options_;
  int listener_ = -1;
  int port_ = 0;
  int next_number_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> frames_sent_{0};
  std::atomic<int> connections_{0};
  mutable std::mutex mutex_;
  std::optional<int> last_number_;
  std::thread thread_;
};

}  // namespace markerservo::test
