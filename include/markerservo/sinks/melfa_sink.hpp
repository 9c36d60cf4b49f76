#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "markerservo/core/pose.hpp"
#include "markerservo/core/sink.hpp"
#include "markerservo/core/sink_settings.hpp"
#include "markerservo/safety/limits_settings.hpp"
#include "markerservo/sinks/melfa_packet.hpp"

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
  std::uint64_t out_of_reach = 0;  ///< replies whose FB_POSE lies beyond the arm's reach:
                                   ///< no seed, no step (see MelfaSink)
  std::uint64_t seeds = 0;         ///< times the target was (re-)seeded from the feedback
  std::uint64_t losses = 0;        ///< times the link went to `lost`
  std::uint64_t deviations = 0;    ///< steps refused: the target would stray beyond max_deviation
  std::uint64_t gimbal_holds = 0;  ///< orientation steps refused near b = +-90 deg
  std::uint64_t speed_capped = 0;  ///< steps whose twist exceeded the limits and was cut to them
  int consecutive_missed = 0;      ///< misses since the last valid reply
  std::uint16_t tcount = 0;        ///< the controller's timeout counter in the last reply
  bool has_feedback = false;       ///< a valid reply has carried FB_POSE
  /// Median interval between consecutive replies over the last 64 [ms]; 0 until 16 are in.
  double measured_cycle_ms = 0;
  /// The measured cycle once differed from sinks.melfa.cycle_ms by more than 20 %; stays set.
  bool cycle_mismatch = false;
  /// With cycle_mismatch: one message saying so, set once (for `markerservo run` to print).
  std::string cycle_message;
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();    ///< last commanded TCP pose [m]
  Eigen::Isometry3d feedback = Eigen::Isometry3d::Identity();  ///< last FB_POSE [m]
  Vector6d feedback_joints = Vector6d::Zero();                 ///< last FB_JOINT J1..J6 [rad]
};

/// One line for a terminal, e.g. "melfa:127.0.0.1:10000 streaming: 812 sent, 811 replies,
/// 1 missed, 0 late, 0 garbage, 1 seeds, 0 losses, tcount 1" (name as given).
[[nodiscard]] std::string describe(const MelfaStatus& s, std::string_view name = "melfa");

/// Reads a command-line sink spec "melfa", "melfa:HOST" or "melfa:HOST:PORT" on top of
/// `base` (the config's sinks.melfa). Throws Error for another prefix or a bad port
/// ("melfa:h:x: PORT must be an integer in [1, 65535]").
[[nodiscard]] MelfaSinkSettings melfa_config_from_spec(std::string_view spec,
                                                       MelfaSinkSettings base);

/// A Mitsubishi MELFA controller (CR750/CR800) driven by real-time external control over UDP
/// (docs/melfa.md).
///
/// Two rates meet here. send() runs on the control loop's thread at its rate (e.g. 100 Hz):
/// it only stores the latest command under a mutex, never blocks on I/O. The sink's own
/// thread runs at the controller's pace: it sends a packet, waits up to reply_timeout_cycles
/// for the reply, and answers each reply with the next packet (but never sooner than a
/// quarter of cycle_ms after the previous one, so a controller that answers at once cannot
/// spin it). A command older than command_timeout_ms, invalid or non-finite, counts as zero
/// (hold).
///
/// Speed in the robot's own time (the thesis's target mode, integrated on the sink's steady
/// clock): each MOVE advances the target by the latest twist, first cut to limits.linear_speed
/// and limits.angular_speed, times the time that really passed since the previous MOVE,
/// at most reply_timeout_cycles * cycle_ms. So between any two MOVEs the target moves at
/// most limits * (the time between their sends), whatever the controller's cycle or reply
/// rate; cycle_ms sets only the timeouts and the pacing. A measured cycle (median reply
/// interval) more than 20 % from cycle_ms is reported once (MelfaStatus::cycle_message).
///
/// Start: NULL packets asking for FB_POSE (dat) and FB_JOINT (dat1); the target is seeded
/// from the first valid reply's FB_POSE, no MOVE before. A FB_POSE beyond the arm's reach
/// (the RV-6S's reach() plus 0.3 m for a tool) is refused: no seed, no step, counted in
/// out_of_reach. Only the controller is heard: the socket is connected to it (connect(2)), and
/// CCount starts at a random value, so a reply must echo a number an outsider cannot guess.
/// Faults: a missed reply re-sends the held target (no step); max_missed in a row switch to
/// `lost` (NULL packets, no motion); the first valid reply after that re-seeds the target
/// from its feedback, so the robot never jumps to a stale target. No windup: a step that
/// would take the target further than max_deviation_mm or max_deviation_deg from the
/// feedback (a robot that cannot follow) is refused, steps back toward the feedback are
/// taken; the commanded target itself never jumps. stop() sends END and ends the thread.
class MelfaSink : public Sink {
 public:
  /// Opens a UDP socket connected to config.host:port and starts the thread; throws Error
  /// for a host that does not resolve, a config out of range (see MelfaSinkSettings) or limits
  /// that are not finite and > 0 ("limits.linear_speed = 0: must be a finite number > 0").
  MelfaSink(const MelfaSinkSettings& config, const LimitsSettings& limits);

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

  /// The configured MXT cycle [s].
  [[nodiscard]] double cycle_s() const { return cycle_s_; }

  /// The tool allowance beyond the arm's reach for a feedback pose [m].
  static constexpr double kToolAllowance_m = 0.3;

 private:
  using Clock = std::chrono::steady_clock;

  struct Latest {
    TwistCommand command;
    Clock::time_point received{};
    bool has = false;
  };

  void run();
  [[nodiscard]] mxt::Packet next_packet(Clock::time_point now);
  void step_target(Clock::time_point now);
  void on_reply(const mxt::Packet& reply, Clock::time_point now);
  void on_miss();
  void note_reply_interval(Clock::time_point now);
  void seed(const Eigen::Isometry3d& feedback, const mxt::Pose& flags);
  [[nodiscard]] Vector6d current_twist();
  bool transmit(const mxt::Packet& p);

  MelfaSinkSettings config_;
  LimitsSettings limits_;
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
  bool step_next_ = false;  // false right after a seed or a miss: the next MOVE holds
  Eigen::Vector3d target_abc_ = Eigen::Vector3d::Zero();  // angles of the last target [rad]
  mxt::Pose target_flags_;
  std::optional<Eigen::Isometry3d> feedback_;  // FB_POSE of the last valid reply, if it had one
  Clock::time_point last_move_at_{};           // when the previous MOVE was sent
  std::optional<Clock::time_point> last_reply_at_;
  std::array<double, 64> reply_intervals_s_{};  // a ring of the latest intervals [s]
  std::size_t reply_intervals_ = 0;             // intervals recorded in all
  std::uint32_t ccount_ = 0;

  std::mutex stop_mutex_;
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::thread thread_;
};

}  // namespace markerservo
