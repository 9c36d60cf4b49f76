#pragma once

#include <cstdint>
#include <string>

#include "markerservo/core/pose.hpp"

namespace markerservo {

/// One command for the robot side, after shaping and the safety layer: the twist in the
/// robot's base frame (axis map applied), limited and checked. Sinks get one per control
/// period, also when there is nothing to do (valid false, twist zero), so a receiver can
/// tell a halted controller from a dead one.
struct TwistCommand {
  std::uint64_t sequence = 0;  ///< increases by one per command of a run
  double time_s = 0;           ///< steady-clock time of the command since the run started [s]
  bool valid = false;          ///< false: the robot must not move (twist is zero)
  Vector6d twist = Vector6d::Zero();  ///< vx vy vz [m/s], wx wy wz [rad/s], robot base frame
};

/// Where commands go: a simulated arm, the space-mouse protocol, UDP, DDS, a robot controller.
/// send() is called from the control loop and must never block it for long: a sink that
/// cannot deliver drops the command and says so through its own status, it does not wait.
class Sink {
 public:
  virtual ~Sink() = default;

  /// Short name for messages, e.g. "sim" or "spnav:/tmp/spnav.sock".
  [[nodiscard]] virtual std::string name() const = 0;

  /// Delivers one command (or drops it without blocking).
  virtual void send(const TwistCommand& command) = 0;

  /// Brings the robot side to rest: a last zero command where the protocol has one, then
  /// releases resources. Idempotent; send() after stop() does nothing.
  virtual void stop() = 0;
};

}  // namespace markerservo
