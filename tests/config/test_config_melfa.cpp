#include <gtest/gtest.h>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::string melfa_error_of(const std::string& yaml) {
  try {
    static_cast<void>(parse_config(yaml, "test.yaml"));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigMelfa, DefaultsAreTheNotes) {
  const MelfaSinkSettings& m = default_config().sinks.melfa;
  EXPECT_EQ(m, MelfaSinkSettings{});
  EXPECT_EQ(m.host, "127.0.0.1");
  EXPECT_EQ(m.port, 10000);
  EXPECT_DOUBLE_EQ(m.cycle_ms, 7.11);
  EXPECT_DOUBLE_EQ(m.reply_timeout_cycles, 2.0);
  EXPECT_EQ(m.max_missed, 10);
  EXPECT_DOUBLE_EQ(m.filter_ms, 10.0);
}

TEST(ConfigMelfa, ParsesEveryKey) {
  const Config c = parse_config(
      "sinks:\n  melfa: {host: 192.168.0.20, port: 10001, cycle_ms: 3.5, reply_timeout_cycles: 3,"
      " max_missed: 4, filter_ms: 0, command_timeout_ms: 50, max_deviation_mm: 20,"
      " max_deviation_deg: 5}\n");
  const MelfaSinkSettings& m = c.sinks.melfa;
  EXPECT_EQ(m.host, "192.168.0.20");
  EXPECT_EQ(m.port, 10001);
  EXPECT_DOUBLE_EQ(m.cycle_ms, 3.5);
  EXPECT_DOUBLE_EQ(m.reply_timeout_cycles, 3.0);
  EXPECT_EQ(m.max_missed, 4);
  EXPECT_DOUBLE_EQ(m.filter_ms, 0.0);
  EXPECT_DOUBLE_EQ(m.command_timeout_ms, 50.0);
  EXPECT_DOUBLE_EQ(m.max_deviation_mm, 20.0);
  EXPECT_DOUBLE_EQ(m.max_deviation_deg, 5.0);
  // Everything else keeps its default.
  EXPECT_EQ(c.robot, default_config().robot);
}

TEST(ConfigMelfa, RoundTripsThroughYaml) {
  Config c = default_config();
  c.sinks.melfa.host = "10.0.0.7";
  c.sinks.melfa.port = 10002;
  c.sinks.melfa.cycle_ms = 3.5;
  c.sinks.melfa.max_missed = 25;
  c.sinks.melfa.filter_ms = 12.5;
  c.sinks.melfa.max_deviation_deg = 1.25;
  EXPECT_EQ(parse_config(to_yaml(c)), c);
  EXPECT_NE(parse_config(to_yaml(default_config())).sinks.melfa, c.sinks.melfa);
}

TEST(ConfigMelfa, ErrorsNameTheKeyTheValueAndTheRule) {
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {port: 0}}"),
            "sinks.melfa.port = 0: must be an integer in [1, 65535]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {port: 70000}}"),
            "sinks.melfa.port = 70000: must be an integer in [1, 65535]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {cycle_ms: 0.5}}"),
            "sinks.melfa.cycle_ms = 0.5: must be a number in [1, 50]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {cycle_ms: fast}}"),
            "sinks.melfa.cycle_ms = \"fast\": must be a number in [1, 50]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {max_missed: 0}}"),
            "sinks.melfa.max_missed = 0: must be an integer in [1, 10000]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {reply_timeout_cycles: 0.5}}"),
            "sinks.melfa.reply_timeout_cycles = 0.5: must be a number in [1, 100]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {max_deviation_mm: 0}}"),
            "sinks.melfa.max_deviation_mm = 0: must be a number in (0, 1000]");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {host: ''}}"),
            "sinks.melfa.host = \"\": must be a non-empty text");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: {cycle: 7}}"),
            "sinks.melfa.cycle: unknown key; allowed keys are host, port, cycle_ms, "
            "reply_timeout_cycles, max_missed, filter_ms, command_timeout_ms, max_deviation_mm, "
            "max_deviation_deg");
  EXPECT_EQ(melfa_error_of("sinks: {melfa: 3}"),
            "sinks.melfa = 3: must be a map with keys host, port, cycle_ms, reply_timeout_cycles, "
            "max_missed, filter_ms, command_timeout_ms, max_deviation_mm, max_deviation_deg");
  EXPECT_EQ(melfa_error_of("sinks: {kuka: {}}"),
            "sinks.kuka: unknown key; allowed keys are spnav, udp, dds, melfa");
}

}  // namespace
}  // namespace markerservo
