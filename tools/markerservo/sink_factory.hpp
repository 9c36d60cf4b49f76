#pragma once

#include <memory>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/sink.hpp"

namespace markerservo {

/// Makes the sink a `--sink` specification names, configured from `config`:
///   sim            the built-in simulated RV-6S arm (robot.home_deg)
///   spnav[:PATH]   the space-mouse server at PATH (default sinks.spnav.socket)
///   udp[:HOST:PORT] the UDP twist stream (default sinks.udp.host and port)
///   dds[:TOPIC]    ROS 2 TwistStamped over DDS (default sinks.dds.topic)
///   melfa[:HOST[:PORT]] a Mitsubishi MELFA controller by MXT (default sinks.melfa)
/// Throws Error naming the specification and the accepted forms for anything else.
[[nodiscard]] std::unique_ptr<Sink> make_sink(const std::string& spec, const Config& config);

/// The accepted forms of a sink specification, for help texts.
[[nodiscard]] std::string sink_forms();

}  // namespace markerservo
