#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "markerservo/core/pose.hpp"
#include "markerservo/kinematics/arm_kinematics.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/sinks/melfa_packet.hpp"

namespace markerservo {

namespace detail {
struct UdpAddress;
}

/// How the MELFA controller simulator behaves (docs/melfa.md, where
/// every assumption about the real controller is listed).
struct MelfaSimOptions {
  std::string host = "127.0.0.1";         ///< address to bind
  int port = 10000;                       ///< UDP port to bind; 0 picks a free one (see port())
  double cycle_ms = 7.11;                 ///< controller cycle [ms], (0, 100]
  double filter_ms = 10.0;                ///< the Mxt low-pass filter's time constant [ms], >= 0
  Vector6d q_home = SimArm::rv6s_home();  ///< joint angles at start [rad], within limits
  /// Cycles without a packet, once streaming, after which the controller stops with an error
  /// that needs restart(); before that it holds the last target [cycles], >= 1.
  int error_after_missed = 20;
  double max_step_mm = 10.0;  ///< a target further than this from the last one: error [mm]
  double max_step_deg = 2.0;  ///< the same for orientation (and each joint of a JOINT target) [deg]
  double reply_delay_ms = 0;  ///< every reply sent this much later (fault injection) [ms]
  int drop_every = 0;         ///< drop every n-th reply (fault injection; 0: none)
  int garbage_every = 0;      ///< before every n-th reply send two garbage datagrams (0: none)
  /// Answer each packet the moment it arrives instead of at the cycle's end, however many
  /// come in a cycle (a stand-in for a controller without pacing: the runaway case). The
  /// arm still moves once per cycle, toward the latest accepted target.
  bool reply_immediately = false;
  std::size_t max_path_samples = 2'000'000;  ///< the path log stops growing here (~14 s/1e5)
};

/// The simulator's state.
enum class MelfaSimState {
  waiting,    ///< no packet yet (the program waits in Mxt)
  streaming,  ///< packets arrive; targets are followed
  error,      ///< stopped with an error (see MelfaSimError); ignores packets until restart()
  ended,      ///< END received: Mxt is over; ignores packets until restart()
};

/// Why the simulator is in its error state.
enum class MelfaSimError {
  none,
  timeout,      ///< error_after_missed cycles without a packet
  target_jump,  ///< a MOVE target beyond max_step_mm / max_step_deg of the last one
};

/// Short lower-case names, e.g. "streaming", "target_jump".
[[nodiscard]] std::string_view to_string(MelfaSimState s);
[[nodiscard]] std::string_view to_string(MelfaSimError e);

/// Counters of a simulator run.
struct MelfaSimStats {
  std::uint64_t cycles = 0;         ///< controller cycles run
  std::uint64_t packets = 0;        ///< valid packets taken (one per cycle at most)
  std::uint64_t moves = 0;          ///< MOVE packets whose target was applied
  std::uint64_t superseded = 0;     ///< valid packets replaced by a later one in the same cycle
  std::uint64_t garbage = 0;        ///< datagrams rejected (size, codes, non-finite, no target)
  std::uint64_t ignored = 0;        ///< valid packets received in the error or ended state
  std::uint64_t missed = 0;         ///< streaming cycles without a packet (held)
  int consecutive_missed = 0;       ///< of those, in a row now
  std::uint64_t replies = 0;        ///< replies sent (or queued when delayed)
  std::uint64_t dropped = 0;        ///< replies dropped by drop_every
  std::uint64_t limit_hits = 0;     ///< cycles where IK met a joint position limit (clamped)
  std::uint64_t speed_limited = 0;  ///< cycles where a joint speed limit slowed the arm
  std::uint64_t overruns = 0;       ///< times the simulator's own thread fell a cycle behind
  std::uint64_t foreign = 0;        ///< datagrams from another address than the first peer's
  double ik_residual_max_mm = 0;    ///< largest position error IK left (unreachable) [mm]
};

/// One cycle of the tool path, for plots.
struct MelfaSimSample {
  double time_s = 0;                                   ///< since the simulator started [s]
  Eigen::Vector3d p_target = Eigen::Vector3d::Zero();  ///< commanded TCP position [m]
  Eigen::Vector3d p_tool = Eigen::Vector3d::Zero();    ///< feedback TCP position [m]
  Eigen::Vector3d abc_tool = Eigen::Vector3d::Zero();  ///< feedback fixed X-Y-Z angles [rad]
  Vector6d q = Vector6d::Zero();                       ///< feedback joint angles [rad]
  MelfaSimState state = MelfaSimState::waiting;
};

/// One MOVE target as the simulator received it, for measuring the commanded speed.
struct MelfaSimMove {
  double time_s = 0;                                   ///< receive time since the start [s]
  Eigen::Vector3d p_target = Eigen::Vector3d::Zero();  ///< the accepted TCP target [m]
};

/// The highest average speed of the targets over any window of at least `window_s` [s]:
/// for each target i, |p_j - p_i| / (t_j - t_i) with j the first target received
/// window_s or more after it [m/s]. 0 when the targets span less than window_s.
/// Precondition: targets in receive order, window_s > 0.
[[nodiscard]] double peak_speed(const std::vector<MelfaSimMove>& moves, double window_s = 0.1);

/// A stand-in for a MELFA controller running `Mxt 1,0,<filter>`: binds UDP, takes at most one
/// packet per cycle (the latest), validates each (garbage is counted, warned about and
/// ignored), follows MOVE targets (POSE or JOINT) through the RV-6S kinematics (numeric IK
/// by damped least squares, joint position limits, the Mxt filter as a first-order lag,
/// joint speed limits), and answers each packet at the cycle's end with the feedback types it
/// asks for and its CCount (or at once with reply_immediately). It serves only its first
/// peer, as the controller program opens one PC address: datagrams from any other address
/// are counted in stats().foreign and ignored until restart(). A streaming cycle without a packet
/// holds the last target; after error_after_missed such cycles in a row it stops in an error state
/// that needs restart(). Runs its own thread from the constructor to stop() or the destructor;
/// every accessor is thread-safe.
class MelfaSim {
 public:
  /// Binds options.host:port and starts; throws Error for bad options or a port in use.
  explicit MelfaSim(const MelfaSimOptions& options);

  /// Stops as stop() does.
  ~MelfaSim();

  MelfaSim(const MelfaSim&) = delete;
  MelfaSim& operator=(const MelfaSim&) = delete;

  /// The bound UDP port (the one picked when options.port was 0).
  [[nodiscard]] int port() const { return port_; }

  /// Ends the thread and closes the socket. Idempotent.
  void stop();

  /// Clears an error or the ended state (as a program restart does), keeping the arm where
  /// it is: the next packet starts streaming again from the current pose.
  void restart();

  /// Fault injection while running: delay every reply [ms] (>= 0), drop every n-th (0 none),
  /// or drop all replies while `drop_all` is true.
  void set_reply_delay_ms(double delay_ms);
  void set_drop_every(int n);
  void set_drop_all(bool drop_all);

  [[nodiscard]] MelfaSimState state() const;
  [[nodiscard]] MelfaSimError error() const;
  [[nodiscard]] MelfaSimStats stats() const;

  /// Feedback joint angles [rad] and TCP pose in the base frame [m].
  [[nodiscard]] Vector6d q() const;
  [[nodiscard]] Eigen::Isometry3d tool_pose() const;

  /// The last commanded (accepted) TCP target [m].
  [[nodiscard]] Eigen::Isometry3d target_pose() const;

  /// One sample per cycle since the start (up to options.max_path_samples).
  [[nodiscard]] std::vector<MelfaSimSample> path() const;

  /// Every accepted MOVE target with its receive time (up to options.max_path_samples).
  [[nodiscard]] std::vector<MelfaSimMove> moves() const;

  /// The first 50 warnings about garbage, e.g. "ignored 100 bytes from 127.0.0.1:4000:
  /// wrong_size"; stats().garbage counts them all.
  [[nodiscard]] std::vector<std::string> warnings() const;

  /// The kinematic model.
  [[nodiscard]] const ArmKinematics& kinematics() const { return kinematics_; }

 private:
  struct Io;
  struct Pending;
  void run();
  void tick(double time_s);
  void take(const std::vector<std::uint8_t>& bytes, const detail::UdpAddress& from, double time_s);
  void handle(const mxt::Packet& p, double time_s);
  void apply_move(const mxt::Packet& p);
  void step_dynamics();
  void reply(const mxt::Packet& request);
  [[nodiscard]] mxt::Data feedback(mxt::DataType t);
  void warn(std::string message);

  MelfaSimOptions options_;
  ArmKinematics kinematics_;
  double cycle_s_;
  int port_ = 0;
  std::unique_ptr<Io> io_;

  mutable std::mutex mutex_;  // guards everything below
  MelfaSimState state_ = MelfaSimState::waiting;
  MelfaSimError error_ = MelfaSimError::none;
  MelfaSimStats stats_;
  Vector6d q_cmd_, q_filtered_, q_;
  Eigen::Isometry3d target_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d target_abc_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d fb_abc_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d f_abc_ = Eigen::Vector3d::Zero();
  std::vector<MelfaSimSample> path_;
  std::vector<MelfaSimMove> moves_;
  bool answered_this_cycle_ = false;  // reply_immediately: a packet was served this cycle
  std::vector<std::string> warnings_;
  std::uint16_t tcount_ = 0;
  double delay_ms_ = 0;
  int drop_every_ = 0;
  bool drop_all_ = false;

  std::mutex stop_mutex_;
  std::atomic<bool> stopping_{false};
  bool stopped_ = false;
  std::thread thread_;
};

/// Writes a simulator path as CSV: time_s, state, target x y z [mm], tool x y z [mm],
/// tool a b c [rad], q1..q6 [rad]. Throws Error when the file cannot be written.
void write_melfa_path_csv(const std::vector<MelfaSimSample>& path,
                          const std::filesystem::path& csv);

/// Writes the MOVE targets as CSV: time_s (receive time), x y z [mm]. Throws Error when the
/// file cannot be written.
void write_melfa_moves_csv(const std::vector<MelfaSimMove>& moves,
                           const std::filesystem::path& csv);

}  // namespace markerservo
