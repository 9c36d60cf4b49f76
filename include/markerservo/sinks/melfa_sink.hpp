#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "markerservo/config/config.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/sinks/melfa_packet.hpp"
#include "markerservo/sinks/sink.hpp"

namespace markerservo {

/// Where the MXT link of a MelfaSink stands.
enum class MelfaLinkState {
  connecting,  ///< NULL packets asking for feedback; no motion before a valid reply
  streaming,   ///< MOVE packets: the target follows the twist
  lost,        ///< max_missed replies in a row missed: NULL packets only (no motion) until
               ///< replies return, then the target is re-seeded from the feedback
  stopped,     ///< END sent; the thread has ended
};

/// Short lower-case name, e.g. "streaming".
[[nodiscard]] std::string_view to_string(MelfaLinkState s);

/// A snapshot of a MelfaSink, for the lead's status line and for tests.
struct MelfaStatus {
  MelfaLinkState state = MelfaLinkState::connecting;
  std::uint64_t sent = 0;          ///< packets sent (NULL, MOVE and END)
  std::uint64_t moves = 0;         ///< MOVE packets whose target advanced by a twist step
  std::uint64_t replies = 0;       ///< valid replies to the packet just sent
  std::uint64_t missed = 0;        ///< cycles whose reply did not come within the timeout
  std::uint64_t late = 0;          ///< valid replies to an earlier packet (ignored)
  std::uint64_t garbage = 0;       ///< datagrams that are not a valid reply (ignored)
  std::uint64_t foreign = 0;       ///< datagrams from another address (ignored)
  std::uint64_t seeds = 0;         ///< times the target was (re-)seeded from the feedback
  std::uint64_t losses = 0;        ///< times the link went to `lost`
  std::uint64_t deviations = 0;    ///< steps refused: the target would stray beyond max_deviation
  std::uint64_t gimbal_holds = 0;  ///< orientation steps refused near b = +-90 deg
  int consecutive_missed = 0;      ///< misses since the last valid reply
  std::uint16_t tcount = 0;        ///< the controller's timeout counter in the last reply
  bool has_feedback = false;       ///< a valid reply has carried FB_POSE
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();    ///< last commanded TCP pose [m]
  Eigen::Isometry3d feedback = Eigen::Isometry3d::Identity();  ///< last FB_POSE [m]
  Vector6d feedback_joints = Vector6d::Zero();                 ///< last FB_JOINT J1..J6 [rad]
};

/// One line for a terminal, e.g. "melfa:127.0.0.1:10000 streaming: 812 sent, 811 replies,
/// 1 missed, 0 late, 0 garbage, 1 seeds, 0 losses, tcount 1" (name as given).
[[nodiscard]] std::string describe(const MelfaStatus& s, std::string_view name = "melfa");

/// Reads a command-line sink spec "melfa", "melfa:HOST" or "melfa:HOST:PORT" on top of
/// `base` (the config's sinks.melfa). Throws Error for another prefix or a bad port
/// ("--sink = melfa:h:x: PORT must be an integer in [1, 65535]").
[[nodiscard]] MelfaConfig melfa_config_from_spec(std::string_view spec, MelfaConfig base);

/// A Mitsubishi MELFA controller (CR750/CR800) driven by real-time external control over UDP
/// (docs/melfa.md).
///
/// Two rates meet here. send() runs on the control loop's thread at its rate (e.g. 100 Hz):
/// it only stores the latest command under a mutex, never blocks on I/O. The sink's own
/// thread runs at the controller's pace: it sends a packet, waits up to reply_timeout_cycles
/// for the reply, and on each reply advances the target by one cycle of the latest command,
/// target += twist * cycle_ms (the thesis's target mode), and sends it. A command older than
/// command_timeout_ms, invalid or non-finite, counts as zero (hold).
///
/// Start: NULL packets asking for FB_POSE (dat) and FB_JOINT (dat1); the target is seeded
/// from the first valid reply's FB_POSE, no MOVE before. Faults: a missed reply re-sends
/// the held target (no step); max_missed in a row switch to `lost` (NULL packets, no
/// motion); the first valid reply after that re-seeds the target from its feedback, so the
/// robot never jumps to a stale target. No windup: a step that would take the target
/// further than max_deviation_mm or max_deviation_deg from the feedback (a robot that cannot
/// follow) is refused, steps back toward the feedback are taken; the commanded target itself
/// never jumps. stop() sends END and ends the thread.
class MelfaSink : public Sink {
 public:
  /// Opens a UDP socket toward config.host:port and starts the thread; throws Error for a
  /// host that does not resolve or a config out of range (see MelfaConfig).
  explicit MelfaSink(const MelfaConfig& config);

  /// Stops as stop() does.
  ~MelfaSink() override;

  MelfaSink(const MelfaSink&) = delete;
  MelfaSink& operator=(const MelfaSink&) = delete;

  /// "melfa:HOST:PORT".
  [[nodiscard]] std::string name() const override;

  /// Stores the command for the next cycle; never blocks on I/O (see class).
  void send(const TwistCommand& command) override;

  /// Sends END, ends the thread. Idempotent.
  void stop() override;

  /// A snapshot of the link and the poses.
  [[nodiscard]] MelfaStatus status() const;

  /// The MXT cycle [s].
  [[nodiscard]] double cycle_s() const { return cycle_s_; }

 private:
  struct Latest {
    TwistCommand command;
    std::chrono::steady_clock::time_point received{};
    bool has = false;
  };

  void run();
  [[nodiscard]] mxt::Packet next_packet();
  void on_reply(const mxt::Packet& reply);
  void on_miss();
  void seed(const Eigen::Isometry3d& feedback, const mxt::Pose& flags);
  [[nodiscard]] Vector6d current_twist();
  bool transmit(const mxt::Packet& p);

  MelfaConfig config_;
  double cycle_s_;
  std::string name_;
  struct Io;  // the socket and the controller's address (src/sinks/melfa_sink.cpp)
  std::unique_ptr<Io> io_;

  mutable std::mutex command_mutex_;
  Latest latest_;

  mutable std::mutex status_mutex_;
  MelfaStatus status_;

  // Owned by the sink's thread.
  MelfaLinkState state_ = MelfaLinkState::connecting;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  bool step_next_ = false;  // false right after a seed: the first MOVE repeats the feedback
  Eigen::Vector3d target_abc_ = Eigen::Vector3d::Zero();  // angles of the last target [rad]
  mxt::Pose target_flags_;
  std::uint32_t ccount_ = 0;

  std::mutex stop_mutex_;
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::thread thread_;
};

}  // namespace markerservo
