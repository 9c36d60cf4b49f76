#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "markerservo/core/sink.hpp"
#include "markerservo/core/sink_settings.hpp"

namespace markerservo {

/// The DDS topic name a ROS 2 node uses for the ROS topic `ros_topic`: the prefix "rt", so
/// "/servo_node/delta_twist_cmds" becomes "rt/servo_node/delta_twist_cmds". Throws Error
/// ("topic = \"x\": must be ...") when `ros_topic` is not an absolute ROS 2 topic name.
[[nodiscard]] std::string ros_topic_to_dds(const std::string& ros_topic);

/// The DDS type name of geometry_msgs/msg/TwistStamped as rosidl generates it:
/// "geometry_msgs::msg::dds_::TwistStamped_".
[[nodiscard]] const char* ros_twist_stamped_type_name();

/// ROS 2 interoperability: publishes every command (or one per 1/rate_hz) as a
/// geometry_msgs/msg/TwistStamped on a DDS topic, exactly as a ROS 2 node on Cyclone DDS
/// would, so MoveIt Servo or any ROS 2 subscriber receives it (docs/sinks.md, "ROS 2 (DDS)").
///
/// The message: header.stamp is the wall-clock (system_clock) time of the publication, like a
/// ROS node's now(); header.frame_id is DdsSinkSettings::frame_id; twist.linear is vx vy vz
/// [m/s] and twist.angular wx wy wz [rad/s] of TwistCommand::twist in the robot's base frame.
/// An invalid command is published as a zero twist (MoveIt Servo treats zeros as stop).
/// QoS: reliable, volatile, keep last 10 (ROS 2's default publisher profile), XCDR1.
///
/// send() never waits: the writer's history is keep-last (a reader in another process that
/// stops acknowledging never fills it), and the reliability max_blocking_time is zero, so a
/// full reliable reader in this process makes Cyclone drop the sample for that reader at once
/// instead of blocking the control loop (Cyclone's default, 100 ms, would block each send()).
/// Cyclone's own threads do discovery, acknowledgements and retransmissions. send() and stop() may
/// be called from different threads; the accessors from any thread.
class DdsSink final : public Sink {
 public:
  /// Counters of what send() did; they only grow.
  struct Stats {
    std::uint64_t commands = 0;   ///< send() calls before stop()
    std::uint64_t published = 0;  ///< samples written (including stop()'s last zero)
    std::uint64_t skipped = 0;    ///< commands not published because of rate_hz
    /// Writes Cyclone reported as failed, never retried: e.g. a reliable reader in this
    /// process had no room (Cyclone then also logs "could not deliver data on time"); readers
    /// in other processes may still have received the sample.
    std::uint64_t failed = 0;
  };

  /// Creates a DDS participant on `config.domain_id`, the topic
  /// ros_topic_to_dds(config.topic) of type geometry_msgs::msg::dds_::TwistStamped_ and its
  /// writer. Throws Error naming the key for a bad config ("topic = \"x\": must be ...",
  /// "domain_id = 300: must be an integer in [0, 232]", "rate_hz = -1: must be 0 ...") and
  /// when Cyclone DDS cannot create an entity (the message has Cyclone's return code).
  /// Cyclone reads its own configuration from the environment variable CYCLONEDDS_URI.
  explicit DdsSink(const DdsSinkSettings& config);

  /// Stops as stop() does.
  ~DdsSink() override;

  DdsSink(const DdsSink&) = delete;
  DdsSink& operator=(const DdsSink&) = delete;

  /// "dds:" and the ROS topic, e.g. "dds:/servo_node/delta_twist_cmds".
  [[nodiscard]] std::string name() const override;

  /// Publishes the command as a TwistStamped stamped with the current wall-clock time,
  /// unless rate_hz > 0 and less than 1/rate_hz [s] of command time (TwistCommand::time_s)
  /// passed since the last publication; a command that turns invalid after a valid one is
  /// published at once. Never blocks, never throws; a failed write counts in stats().failed.
  void send(const TwistCommand& command) override;

  /// Publishes a last zero twist, waits at most 100 ms for reliable readers to acknowledge
  /// it, and deletes the DDS entities. Idempotent; send() afterwards does nothing.
  void stop() override;

  /// Number of DDS readers currently matched with the writer (a ROS 2 subscription of the
  /// topic and type counts as one each); 0 after stop().
  [[nodiscard]] int matched_readers() const;

  /// What send() did so far.
  [[nodiscard]] Stats stats() const;

  /// The configuration in use.
  [[nodiscard]] const DdsSinkSettings& config() const { return config_; }

  /// The DDS topic name, e.g. "rt/servo_node/delta_twist_cmds".
  [[nodiscard]] const std::string& dds_topic() const { return dds_topic_; }

 private:
  struct Entities;
  void publish(const TwistCommand& command);

  DdsSinkSettings config_;
  std::string dds_topic_;
  double period_s_ = 0;  // 0: publish every command

  mutable std::mutex mutex_;  // serialises send() and stop(); guards the entities
  std::unique_ptr<Entities> dds_;
  bool stopped_ = false;
  bool have_published_ = false;
  bool last_valid_ = false;
  double next_due_s_ = 0;  // command time of the next scheduled publication [s]

  std::atomic<std::uint64_t> commands_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::uint64_t> failed_{0};
};

}  // namespace markerservo
