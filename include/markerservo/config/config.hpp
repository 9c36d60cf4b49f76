#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera.hpp"

namespace markerservo {

/// How the control law turns feature errors into a twist (read by `run`).
struct ServoSettings {
  std::string law = "pose";          ///< triangles | least_squares | pose | geometric
  std::string interaction = "mean";  ///< where L_s is evaluated: current | desired | mean
  std::string depth =
      "measured";  ///< measured (board depth from the marker sizes) | per_marker | constant
  double constant_depth = 0.8;       ///< depth used when depth = constant [m]
  double gain_linear = 1.0;          ///< commanded speed per displacement [1/s]
  double gain_angular = 1.0;         ///< commanded rate per rotation [1/s]
  double dead_zone_linear = 0.01;    ///< displacement below which an axis reads zero [m]
  double dead_zone_angular = 0.035;  ///< rotation below which an axis reads zero [rad]
  /// Frames the armed pose is averaged over, outliers rejected (1: the arming frame alone) [-]
  int arm_frames = 10;
  /// Standard deviation of a marker centre's noise, for the pose law's per-axis noise [px]
  double noise_px = 0.09;
  /// An axis starts commanding when its displacement exceeds this many of its own standard
  /// deviations (and its dead zone) [-]
  double start_sigmas = 3.0;
  /// A commanding axis stops when its displacement falls below this many (and its dead zone) [-]
  double stop_sigmas = 2.0;
  /// The One Euro filter (Casiez et al., CHI 2012) on the displacement before the dead zones:
  /// its cut-off at rest; 0 turns it off [Hz]
  double smooth_min_cutoff_hz = 0.0;
  /// How fast the cut-off rises with the axis's speed, in dead zones per second [Hz s / zone]
  double smooth_beta = 0.0;
  double smooth_d_cutoff_hz = 1.0;  ///< cut-off of the speed the filter adapts to [Hz]
  double frame_rate_hz = 30.0;      ///< frames per second the controller is given [Hz]
  std::array<double, 6> sensitivity{1, 1, 1, 1, 1, 1};  ///< per-axis factor on the gains x..rz [-]
  bool normalise = false;  ///< the thesis's normalisation: each part at its maximum speed
  bool operator==(const ServoSettings&) const = default;
};

/// Limits enforced by the safety layer between the control law and every sink.
struct LimitsSettings {
  double linear_speed = 0.25;  ///< maximum linear speed [m/s]
  double angular_speed = 0.5;  ///< maximum angular speed [rad/s]
  double linear_accel = 1.0;   ///< maximum linear acceleration [m/s^2]
  double angular_accel = 2.0;  ///< maximum angular acceleration [rad/s^2]
  double watchdog_ms = 100.0;  ///< stale frame or twist age that halts every sink [ms]
  bool operator==(const LimitsSettings&) const = default;
};

/// Axis map from the controller's camera axes to the robot's base axes: entry i names the
/// signed camera axis that drives robot axis i (x, y, z, rx, ry, rz), e.g. "-x".
struct AxesSettings {
  std::array<std::string, 6> map{"x", "y", "z", "rx", "ry", "rz"};
  bool operator==(const AxesSettings&) const = default;
};

/// The robot side: the control loop's rate (for every sink) and the simulated arm.
struct RobotSettings {
  double rate_hz = 100.0;  ///< control loop rate, commands per second to every sink [Hz]
  /// Home joint angles of the simulated RV-6S, J1..J6 [deg], within its joint limits.
  std::array<double, 6> home_deg{0, 0, 45, 0, 45, 0};
  bool operator==(const RobotSettings&) const = default;
};

/// The space-mouse drop-in (SpnavServer): where its socket is and what full deflection reads.
struct SpnavSinkSettings {
  /// Socket path; `auto` is $XDG_RUNTIME_DIR/markerservo-spnav.sock, or without
  /// XDG_RUNTIME_DIR ${TMPDIR:-/tmp}/markerservo-UID/spnav.sock in a directory of mode 0700
  /// that the server creates and checks (see resolve_spnav_socket).
  std::string socket = "auto";
  int full_scale = 350;  ///< counts sent at limits.linear_speed / limits.angular_speed [counts]
  bool operator==(const SpnavSinkSettings&) const = default;
};

/// The UDP twist stream (UdpSink).
struct UdpSinkSettings {
  std::string host = "127.0.0.1";  ///< receiver: a host name or a numeric IPv4 / IPv6 address
  int port = 47800;                ///< receiver's UDP port
  std::string format = "json";     ///< json | binary (docs/sinks.md, "UDP twist stream")
  bool operator==(const UdpSinkSettings&) const = default;
};

// The DDS sink's rules live here, not in sinks/dds_sink: the reader checks sinks.dds also in a
// build without DDS (MARKERSERVO_DDS=OFF), and the core must not depend on the sinks.

/// The longest ROS 2 topic name the DDS sink takes [characters].
inline constexpr std::size_t kMaxRosTopicLength = 200;

/// Whether `ros_topic` is an absolute ROS 2 topic name: "/" followed by tokens of letters,
/// digits and underscores separated by single "/", no token starting with a digit, no
/// trailing "/", at most 200 characters (e.g. "/servo_node/delta_twist_cmds").
[[nodiscard]] bool is_ros_topic_name(const std::string& ros_topic);

/// The rule is_ros_topic_name() checks, worded for error messages.
[[nodiscard]] const std::string& ros_topic_name_rule();

/// The largest DDS domain id (the RTPS port mapping's limit, as ROS_DOMAIN_ID's).
inline constexpr int kMaxDdsDomainId = 232;

/// The rule for DdsSinkSettings::rate_hz, worded for error messages.
inline constexpr const char* kDdsRateRule = "must be 0 (every command) or a number in [1, 1000]";

/// The ROS 2 sink: geometry_msgs/msg/TwistStamped over DDS (docs/sinks.md, "ROS 2 (DDS)").
struct DdsSinkSettings {
  /// Absolute ROS 2 topic name; the DDS topic is "rt" + topic. The default is MoveIt Servo's
  /// twist input (its node servo_node, its topic ~/delta_twist_cmds).
  std::string topic = "/servo_node/delta_twist_cmds";
  std::string frame_id = "base_link";  ///< header.frame_id: the frame of the twist, the robot base
  int domain_id = 0;                   ///< DDS domain, what ROS 2 calls ROS_DOMAIN_ID, 0..232
  double rate_hz = 0;  ///< publications per second [Hz], 1..1000; 0: every command (robot.rate_hz)
  bool operator==(const DdsSinkSettings&) const = default;
};

/// A Mitsubishi MELFA controller driven by real-time external control (MXT) over UDP
/// (docs/melfa.md): the `sinks.melfa` section.
struct MelfaSinkSettings {
  std::string host = "127.0.0.1";  ///< the controller's IPv4 address or host name
  int port = 10000;                ///< the controller's UDP port (MXT listens on 10000)
  /// The controller's MXT cycle [ms]: 7.11 on CR750/CR751 and CR800-Q, 3.5 on CR800-R/D.
  double cycle_ms = 7.11;
  /// A reply is waited for this many cycles before the cycle counts as missed [cycles].
  double reply_timeout_cycles = 2.0;
  /// Consecutive missed replies after which the sink stops commanding motion [cycles].
  int max_missed = 10;
  /// The Mxt filter of the controller program (`Mxt 1,0,<filter_ms>`) [ms]; the sink sends
  /// nothing of it, the simulator applies it, docs/melfa.md's program must use the same.
  double filter_ms = 10.0;
  /// A twist older than this (no send() since) counts as zero [ms].
  double command_timeout_ms = 100.0;
  /// The target is never stepped further than this from the feedback (no windup when the
  /// robot cannot follow) [mm].
  double max_deviation_mm = 50.0;
  /// The same for the orientation [deg].
  double max_deviation_deg = 10.0;
  bool operator==(const MelfaSinkSettings&) const = default;
};

/// The sinks' own settings, one struct per sink.
struct SinksSettings {
  SpnavSinkSettings spnav;
  UdpSinkSettings udp;
  DdsSinkSettings dds;
  MelfaSinkSettings melfa;
  bool operator==(const SinksSettings&) const = default;
};

/// The whole configuration file. See docs/configuration.md for every key.
struct Config {
  CameraModel camera;
  BoardModel board;
  ServoSettings servo;
  LimitsSettings limits;
  AxesSettings axes;
  RobotSettings robot;
  SinksSettings sinks;
  bool operator==(const Config&) const = default;
};

/// Parses a configuration from YAML text. `origin` names the source in error messages.
/// Throws Error naming the key, the bad value and what is allowed.
[[nodiscard]] Config parse_config(const std::string& yaml_text,
                                  const std::string& origin = "config");

/// Reads and parses a configuration file. Throws Error (also for an unreadable file).
[[nodiscard]] Config load_config(const std::filesystem::path& path);

/// The built-in default configuration (the same as config/default.yaml).
[[nodiscard]] Config default_config();

/// Serialises a configuration to YAML; parse_config(to_yaml(c)) == c.
[[nodiscard]] std::string to_yaml(const Config& config);

}  // namespace markerservo
