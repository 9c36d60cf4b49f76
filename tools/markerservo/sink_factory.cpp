#include "sink_factory.hpp"

#include <fmt/format.h>

#include "markerservo/core/error.hpp"
#include "markerservo/robot/sim_arm.hpp"
#include "markerservo/robot/sim_arm_sink.hpp"
#ifdef MARKERSERVO_WITH_DDS
#include "markerservo/sinks/dds_sink.hpp"
#endif
#include "markerservo/sinks/melfa_sink.hpp"
#include "markerservo/sinks/spnav_server.hpp"
#include "markerservo/sinks/udp_sink.hpp"

namespace markerservo {

std::string sink_forms() {
  return "sim, spnav (the socket of sinks.spnav.socket), spnav:PATH, udp (sinks.udp.host and "
         "port), udp:HOST:PORT, "
#ifdef MARKERSERVO_WITH_DDS
         "dds (sinks.dds.topic), dds:TOPIC, "
#endif
         "melfa (sinks.melfa.host and port), melfa:HOST[:PORT]";
}

std::unique_ptr<Sink> make_sink(const std::string& spec, const Config& config) {
  if (spec == "sim") {
    const Vector6d q_home = SimArm::joints_from_degrees(config.robot.home_deg);
    return std::make_unique<SimArmSink>(SimArm(ArmKinematics::rv6s(), q_home), config.limits);
  }
  if (spec == "spnav" || spec.rfind("spnav:", 0) == 0) {
    SpnavSinkSettings c = config.sinks.spnav;
    if (spec.size() > 6) c.socket = spec.substr(6);
    if (c.socket != "auto" && (c.socket.empty() || c.socket[0] != '/' || c.socket.size() > 107)) {
      throw Error(
          fmt::format("--sink = {}: the socket must be an absolute path of at most 107 "
                      "bytes",
                      spec));
    }
    return std::make_unique<SpnavServer>(c, config.limits);
  }
  if (spec == "udp" || spec.rfind("udp:", 0) == 0) {
    UdpSinkSettings c = config.sinks.udp;
    if (spec.size() > 4) {
      // HOST:PORT; the port is after the last colon, so an IPv6 host keeps its colons.
      const std::string rest = spec.substr(4);
      const std::size_t colon = rest.rfind(':');
      int port = 0;
      try {
        std::size_t used = 0;
        port = colon == std::string::npos ? 0 : std::stoi(rest.substr(colon + 1), &used);
        if (used != rest.size() - colon - 1) port = 0;
      } catch (const std::exception&) {
        port = 0;
      }
      if (colon == 0 || colon == std::string::npos || port < 1 || port > 65535) {
        throw Error(
            fmt::format("--sink = {}: must be udp:HOST:PORT with a port in [1, 65535]", spec));
      }
      c.host = rest.substr(0, colon);
      if (c.host.size() > 2 && c.host.front() == '[' && c.host.back() == ']') {
        c.host = c.host.substr(1, c.host.size() - 2);
      }
      c.port = port;
    }
    return std::make_unique<UdpSink>(c);
  }
  if (spec == "dds" || spec.rfind("dds:", 0) == 0) {
    // ROS topic names have no colon, so the topic is everything after the first one.
    DdsSinkSettings c = config.sinks.dds;
    if (spec.size() > 4) c.topic = spec.substr(4);
    if (!is_ros_topic_name(c.topic)) {
      throw Error(fmt::format("--sink = {}: the topic {}", spec, ros_topic_name_rule()));
    }
#ifdef MARKERSERVO_WITH_DDS
    return std::make_unique<DdsSink>(c);
#else
    throw Error(fmt::format(
        "--sink = {}: this build has no DDS sink (configured with MARKERSERVO_DDS=OFF, as it is "
        "when Cyclone DDS is not found)",
        spec));
#endif
  }
  if (spec == "melfa" || spec.rfind("melfa:", 0) == 0) {
    return std::make_unique<MelfaSink>(melfa_config_from_spec(spec, config.sinks.melfa),
                                       config.limits);
  }
  throw Error(fmt::format("--sink = {}: unknown sink; use {}", spec, sink_forms()));
}

}  // namespace markerservo
