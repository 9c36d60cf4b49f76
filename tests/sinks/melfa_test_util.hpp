#pragma once
// Helpers of the MELFA tests: a raw UDP peer and waiting for a condition.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <thread>
#include <vector>

#include "markerservo/sinks/melfa_packet.hpp"

namespace markerservo::test {

/// Polls `condition` every 2 ms until it holds or `timeout_s` passes; its last value.
/// Timeouts are generous: the tests run on a busy 2-core machine.
inline bool wait_for(const std::function<bool()>& condition, double timeout_s = 5.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}

/// A UDP socket on 127.0.0.1 (port 0: any) that sends to and receives from anyone.
class RawPeer {
 public:
  explicit RawPeer(int port = 0) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    ok_ = ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~RawPeer() { ::close(fd_); }
  RawPeer(const RawPeer&) = delete;
  RawPeer& operator=(const RawPeer&) = delete;

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] int port() const { return port_; }

  void send_to(int port, std::span<const std::uint8_t> bytes) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    (void)::sendto(fd_, bytes.data(), bytes.size(), 0, reinterpret_cast<sockaddr*>(&a), sizeof a);
  }

  /// Turns on kernel receive time stamps (SO_TIMESTAMPNS) for receive_stamped().
  void enable_timestamps() {
    const int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one);
  }

  /// One datagram within timeout_s with the kernel's receive time [s, CLOCK_REALTIME] (needs
  /// enable_timestamps(); 0 without) and the port it came from.
  std::optional<std::vector<std::uint8_t>> receive_stamped(double timeout_s, double* stamp_s,
                                                           int* from_port = nullptr) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) return std::nullopt;
    std::vector<std::uint8_t> b(2048);
    sockaddr_in a{};
    iovec iov{b.data(), b.size()};
    alignas(cmsghdr) char control[256];
    msghdr m{};
    m.msg_name = &a;
    m.msg_namelen = sizeof a;
    m.msg_iov = &iov;
    m.msg_iovlen = 1;
    m.msg_control = control;
    m.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &m, 0);
    if (n < 0) return std::nullopt;
    b.resize(static_cast<std::size_t>(n));
    *stamp_s = 0;
    for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        *stamp_s = static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
      }
    }
    if (from_port) *from_port = ntohs(a.sin_port);
    return b;
  }

  /// One datagram within timeout_s, and the port it came from.
  std::optional<std::vector<std::uint8_t>> receive(double timeout_s, int* from_port = nullptr) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout_s * 1000)) <= 0) return std::nullopt;
    std::vector<std::uint8_t> b(2048);
    sockaddr_in a{};
    socklen_t len = sizeof a;
    const ssize_t n = ::recvfrom(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&a), &len);
    if (n < 0) return std::nullopt;
    b.resize(static_cast<std::size_t>(n));
    if (from_port) *from_port = ntohs(a.sin_port);
    return b;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
  bool ok_ = false;
};

/// One MOVE target as the stand-in received it.
struct ReceivedMove {
  double time_s = 0;                            ///< kernel receive time [s] (CLOCK_REALTIME)
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< the target's position [m]
};

/// A stand-in MXT controller on loopback, on its own thread: answers every packet with
/// FB_POSE (the last MOVE target, or `home`) and FB_JOINT (zeros), echoing CCount, either at
/// the end of its cycle (the latest packet of the cycle) or, with cycle_ms = 0, at once.
/// Records every MOVE target with the kernel's receive time stamp, so the commanded speed is
/// measured on the controller's side, independent of the stand-in thread's scheduling.
class StandInController {
 public:
  StandInController(double cycle_ms, const mxt::Pose& home) : home_(home) {
    peer_.enable_timestamps();
    cycle_s_ = cycle_ms / 1000.0;
    thread_ = std::thread([this] { run(); });
  }
  ~StandInController() {
    done_.store(true);
    thread_.join();
  }
  StandInController(const StandInController&) = delete;
  StandInController& operator=(const StandInController&) = delete;

  [[nodiscard]] int port() const { return peer_.port(); }
  [[nodiscard]] std::vector<ReceivedMove> moves() const {
    const std::lock_guard lock(mutex_);
    return moves_;
  }
  [[nodiscard]] std::size_t replies() const {
    const std::lock_guard lock(mutex_);
    return replies_;
  }
  /// The median interval between its last `last` replies (all with 0) [ms], the cycle it
  /// really kept: on a loaded machine its thread misses ticks and answers later than its
  /// nominal cycle; 0 with fewer than two replies.
  [[nodiscard]] double kept_cycle_ms(std::size_t last = 0) const {
    const std::lock_guard lock(mutex_);
    const std::size_t n = last == 0 ? reply_s_.size() : std::min(last + 1, reply_s_.size());
    if (n < 2) return 0;
    std::vector<double> intervals;
    for (std::size_t i = reply_s_.size() - n + 1; i < reply_s_.size(); ++i) {
      intervals.push_back(reply_s_[i] - reply_s_[i - 1]);
    }
    std::nth_element(intervals.begin(),
                     intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2),
                     intervals.end());
    return 1000.0 * intervals[intervals.size() / 2];
  }

 private:
  void answer(const mxt::Packet& request, int to_port) {
    mxt::Packet r;
    r.command = request.command;
    r.send_type = request.send_type;
    r.recv_type = mxt::DataType::fb_pose;
    r.dat = pose_;
    r.extra[0].type = mxt::DataType::fb_joint;
    r.extra[0].dat = mxt::Joint{};
    r.ccount = request.ccount;
    peer_.send_to(to_port, mxt::encode(r, mxt::Direction::to_pc));
    const std::lock_guard lock(mutex_);
    ++replies_;
    reply_s_.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count());
  }
  void take(const std::vector<std::uint8_t>& bytes, double stamp_s) {
    const mxt::Decoded d = mxt::decode(bytes, mxt::Direction::to_controller);
    if (d.status != mxt::DecodeStatus::ok) return;
    if (const auto* target = std::get_if<mxt::Pose>(&d.packet->dat);
        target && d.packet->command == mxt::Command::move) {
      pose_ = *target;
      const std::lock_guard lock(mutex_);
      moves_.push_back({stamp_s, Eigen::Vector3d(target->x, target->y, target->z) / 1000.0});
    }
    pending_ = *d.packet;
  }
  void run() {
    pose_ = home_;
    using Clock = std::chrono::steady_clock;
    auto next_tick = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(cycle_s_));
    while (!done_.load()) {
      const double wait_s =
          cycle_s_ > 0
              ? std::max(0.0, std::chrono::duration<double>(next_tick - Clock::now()).count())
              : 0.02;
      double stamp_s = 0;
      int from = 0;
      if (auto b = peer_.receive_stamped(wait_s, &stamp_s, &from)) {
        take(*b, stamp_s);
        from_ = from;
        if (cycle_s_ == 0 && pending_) {
          answer(*pending_, from_);
          pending_.reset();
        }
      }
      if (cycle_s_ > 0 && Clock::now() >= next_tick) {
        if (pending_) answer(*pending_, from_);
        pending_.reset();
        next_tick +=
            std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cycle_s_));
        if (next_tick < Clock::now()) next_tick = Clock::now();
      }
    }
  }

  RawPeer peer_;
  mxt::Pose home_, pose_;
  double cycle_s_ = 0;
  std::optional<mxt::Packet> pending_;
  int from_ = 0;
  mutable std::mutex mutex_;
  std::vector<ReceivedMove> moves_;
  std::size_t replies_ = 0;
  std::vector<double> reply_s_;  // when each reply went out, steady clock [s]
  std::atomic<bool> done_{false};
  std::thread thread_;
};

/// The highest average speed between a received target and the first one received
/// `window_s` or more after it [m/s] (as markerservo::peak_speed, on the stand-in's records).
inline double peak_speed(const std::vector<ReceivedMove>& moves, double window_s = 0.1) {
  double peak = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < moves.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < moves.size() && moves[j].time_s - moves[i].time_s < window_s) ++j;
    if (j >= moves.size()) break;
    peak = std::max(peak, (moves[j].p - moves[i].p).norm() / (moves[j].time_s - moves[i].time_s));
  }
  return peak;
}

}  // namespace markerservo::test
