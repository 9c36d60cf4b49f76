#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::string default_text() {
  std::ifstream in(std::string(MARKERSERVO_SOURCE_DIR) + "/config/default.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The message of the Error that parsing `yaml` throws, or "" when it parses.
std::string error_of(const std::string& yaml) {
  try {
    static_cast<void>(parse_config(yaml, "test.yaml"));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// The default file with one line replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string text = default_text();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(Config, ShippedFileIsTheBuiltInDefault) {
  EXPECT_EQ(load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/default.yaml"),
            default_config());
  const Config c = default_config();
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_NEAR(c.camera.hfov_deg(), 60.0, 1e-9);
  EXPECT_EQ(c.board.markers[0].inner, "red");
  EXPECT_EQ(c.board.colour("red").hsv.h_lo, 170);
  EXPECT_TRUE(c.board.colour("red").hsv.wraps());
}

// The shipped boards with narrow margins and with a plate of the outer squares' black: the
// default markers and colours, the plate 3 mm beyond the outer squares (the default: 10 mm).
TEST(Config, ShippedNarrowMarginAndBlackPlateBoards) {
  const Config d = default_config();
  for (const char* name : {"narrow-margins", "black-plate"}) {
    const Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/" + name + ".yaml");
    EXPECT_EQ(c.board.name, name);
    EXPECT_EQ(c.board.markers, d.board.markers) << name;
    EXPECT_EQ(c.board.colours, d.board.colours) << name;
    EXPECT_EQ(c.camera, d.camera) << name;
    const double margin_x = 0.5 * c.board.width - 0.075 - 0.5 * c.board.outer_size;
    const double margin_y = 0.5 * c.board.height - 0.044 - 0.5 * c.board.outer_size;
    EXPECT_NEAR(margin_x, 0.003, 1e-9) << name;
    EXPECT_NEAR(margin_y, 0.003, 1e-9) << name;
  }
  EXPECT_EQ(
      load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/narrow-margins.yaml").board.plate,
      d.board.plate);
  EXPECT_EQ(
      load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/black-plate.yaml").board.plate,
      d.board.colour("black").print);
}

TEST(Config, RoundTripsThroughYaml) {
  Config c = default_config();
  c.camera.distortion = {0.1, -0.01, 0.001, 0.002, 0.0};
  c.board.filter_size = 0.05;
  for (auto& m : c.board.markers) m.filter = "blue";
  for (auto& m : c.board.markers) m.outer = "black";
  c.board.markers[3].inner = "red";
  c.servo.law = LawKind::triangles;
  c.servo.interaction = InteractionAt::desired;
  c.servo.depth = DepthMode::per_marker;
  c.servo.sensitivity = {1, 1, 2.5, 1, 1, 0.5};
  c.servo.normalise = true;
  c.limits.linear_speed = 0.1;
  c.axes.map = {"-x", "z", "y", "-rx", "rz", "ry"};
  c.robot.rate_hz = 250;
  c.robot.home_deg = {10, -20.5, 60, 5, -30, 90};
  c.sinks.dds = {"/arm_1/servo_node/delta_twist_cmds", "world", 42, 50.0};
  c.detector = {ColourAdaptation::off, 0.25, 4.0};
  c.capture.auto_exposure = false;
  c.capture.exposure = 156;
  c.capture.gain = 32;
  c.capture.auto_white_balance = false;
  c.capture.white_balance_k = 4600;
  c.capture.autofocus = false;
  c.capture.focus = 0;
  EXPECT_EQ(parse_config(to_yaml(c)), c);
}

TEST(Config, DetectorSection) {
  const Config d = default_config();
  EXPECT_EQ(d.detector.adaptation, ColourAdaptation::off);
  EXPECT_DOUBLE_EQ(d.detector.adaptation_rate, 0.5);
  EXPECT_DOUBLE_EQ(d.detector.max_gain, 8.0);
  const Config c = parse_config("detector: {colour_adaptation: board, max_gain: 3}");
  EXPECT_EQ(c.detector.adaptation, ColourAdaptation::board);
  EXPECT_DOUBLE_EQ(c.detector.max_gain, 3.0);
  EXPECT_EQ(error_of("detector: {colour_adaptation: auto}"),
            "detector.colour_adaptation = \"auto\": must be one of off, board");
  EXPECT_EQ(error_of("detector: {colour_adaptation: [board]}"),
            "detector.colour_adaptation = [board]: must be one of off, board");
  EXPECT_EQ(error_of("detector: {adaptation_rate: 0}"),
            "detector.adaptation_rate = 0: must be a number in (0, 1]");
  EXPECT_EQ(error_of("detector: {max_gain: 0.5}"),
            "detector.max_gain = 0.5: must be a number in [1, 64]");
  EXPECT_EQ(error_of("detector: {colour_adaption: off}"),
            "detector.colour_adaption: unknown key; allowed keys are colour_adaptation, "
            "adaptation_rate, max_gain");
  EXPECT_EQ(error_of("detector: off"),
            "detector = \"off\": must be a map with keys colour_adaptation, adaptation_rate, "
            "max_gain");
}

TEST(Config, CameraControls) {
  EXPECT_TRUE(default_config().capture.empty());
  const Config c = parse_config(
      "camera: {auto_exposure: false, exposure: 120, gain: 0, auto_white_balance: false, "
      "white_balance_k: 4600, autofocus: false, focus: 10}");
  EXPECT_EQ(c.capture.auto_exposure, false);
  EXPECT_EQ(c.capture.exposure, 120.0);
  EXPECT_EQ(c.capture.gain, 0.0);
  EXPECT_EQ(c.capture.auto_white_balance, false);
  EXPECT_EQ(c.capture.white_balance_k, 4600.0);
  EXPECT_EQ(c.capture.autofocus, false);
  EXPECT_EQ(c.capture.focus, 10.0);
  EXPECT_EQ(c.camera, default_config().camera);
  EXPECT_EQ(error_of("camera: {auto_exposure: maybe}"),
            "camera.auto_exposure = \"maybe\": must be true or false");
  EXPECT_EQ(error_of("camera: {exposure: -3}"),
            "camera.exposure = -3: must be a number in [0, 100000]");
  EXPECT_EQ(error_of("camera: {white_balance_k: 500}"),
            "camera.white_balance_k = 500: must be a number in [1000, 15000]");
  EXPECT_EQ(error_of("camera: {gain: abc}"),
            "camera.gain = \"abc\": must be a number in [0, 100000]");
  EXPECT_EQ(error_of("camera: {auto_exposure: true, exposure: 100}"),
            "camera.exposure = 100: needs camera.auto_exposure = false (the driver refuses a "
            "manual value while its automatic mode is on)");
  EXPECT_EQ(error_of("camera: {autofocus: true, focus: 5}"),
            "camera.focus = 5: needs camera.autofocus = false (the driver refuses a manual value "
            "while its automatic mode is on)");
}

TEST(Config, EmptyFileMeansAllDefaults) { EXPECT_EQ(parse_config(""), default_config()); }

TEST(Config, IntrinsicsInsteadOfFieldOfView) {
  const Config c =
      parse_config("camera: {width: 800, height: 600, fx: 700, fy: 710, cx: 400, cy: 300}");
  EXPECT_EQ(c.camera.width, 800);
  EXPECT_DOUBLE_EQ(c.camera.fy, 710);
}

TEST(Config, ErrorsNameTheKeyTheValueAndWhatIsAllowed) {
  EXPECT_EQ(error_of("camera: {width: abc}"),
            "camera.width = \"abc\": must be an integer in [16, 8192]");
  EXPECT_EQ(error_of("camera: {width: 8}"), "camera.width = 8: must be an integer in [16, 8192]");
  EXPECT_EQ(error_of("camera: {widht: 640}"),
            "camera.widht: unknown key; allowed keys are width, height, hfov_deg, fx, fy, cx, cy, "
            "distortion, calibration_file, auto_exposure, exposure, gain, auto_white_balance, "
            "white_balance_k, autofocus, focus");
  EXPECT_EQ(error_of("camera: {hfov_deg: 60, fx: 500}"),
            "camera.hfov_deg: give either hfov_deg or fx, fy, cx, cy, not both");
  EXPECT_EQ(error_of("camera: {fx: 500}"), "camera.fy: missing; this key is required");
  EXPECT_EQ(error_of("limits: {linear_speed: -1}"),
            "limits.linear_speed = -1: must be a number in (0, 10]");
  EXPECT_EQ(error_of("limits: {linear_speed: .nan}"),
            "limits.linear_speed = .nan: must be a number in (0, 10]");
  EXPECT_EQ(error_of("servo: {start_sigmas: 1, stop_sigmas: 2}"),
            "servo.stop_sigmas = 2: must be <= servo.start_sigmas (1)");
  EXPECT_EQ(error_of("servo: {arm_frames: 0}"),
            "servo.arm_frames = 0: must be an integer in [1, 300]");
  EXPECT_EQ(error_of("servo: {law: magic}"),
            "servo.law = \"magic\": must be one of triangles, least_squares, pose, geometric");
  EXPECT_EQ(error_of("servo: {law: [pose]}"),
            "servo.law = [pose]: must be one of triangles, least_squares, pose, geometric");
  EXPECT_EQ(error_of("servo: {interaction: middle}"),
            "servo.interaction = \"middle\": must be one of current, desired, mean");
  EXPECT_EQ(error_of("servo: {depth: board}"),
            "servo.depth = \"board\": must be one of measured, per_marker, constant");
  EXPECT_EQ(error_of("servo: {sensitivity: [1, 1, 1]}"),
            "servo.sensitivity = [1, 1, 1]: must be a list of 6 numbers in [0, 100]");
  EXPECT_EQ(error_of("servo: {sensitivity: [1, 1, 1, 1, 1, -2]}"),
            "servo.sensitivity = [1, 1, 1, 1, 1, -2]: must be a list of 6 numbers in [0, 100]");
  EXPECT_EQ(error_of("servo: {normalise: maybe}"),
            "servo.normalise = \"maybe\": must be true or false");
  EXPECT_EQ(
      error_of("axes: {map: [x, x, z, rx, ry, rz]}")
          .rfind("axes.map = [x, x, z, rx, ry, rz]: must be a list of 6 signed camera axes", 0),
      0u);
  EXPECT_EQ(error_of("camera: [1, 2]"),
            "camera = [1, 2]: must be a map with keys width, height, hfov_deg, fx, fy, cx, cy, "
            "distortion, calibration_file, auto_exposure, exposure, gain, auto_white_balance, "
            "white_balance_k, autofocus, focus");
  EXPECT_EQ(error_of("colours: {}"),
            "board: give `colours` and `board` together (the board names colours)");
}

// Found by fuzz_config: a board without `markers` threw yaml-cpp's InvalidNode, which the CLI
// reported as "failed: invalid node" with exit 1 instead of a usage error naming the key.
TEST(Config, AMissingRequiredSectionIsAnErrorNamingIt) {
  std::string text = default_text();
  text = text.substr(0, text.find("  markers:"));
  EXPECT_EQ(error_of(text),
            "board.markers: missing; this key is required (a map with keys A, B, C, D)");
}

TEST(Config, BoardAndColourErrors) {
  EXPECT_EQ(error_of(with("h: [170, 10]", "h: [190, 10]")),
            "colours.red.h = [190, 10]: must be a pair [low, high] of integers in [0, 180]");
  EXPECT_EQ(error_of(with("s: [125, 255]", "s: [200, 100]")),
            "colours.red.s = [200, 100]: low must not exceed high");
  EXPECT_EQ(error_of(with("print: \"#d42a2a\"", "print: red")),
            "colours.red.print = \"red\": must be an sRGB colour written \"#rrggbb\"");
  EXPECT_EQ(error_of(with("inner: red,", "inner: purple,")),
            "board.markers.A.inner = \"purple\": must name a colour defined in `colours` (red, "
            "yellow, green, blue, black)");
  EXPECT_EQ(error_of(with("outer_size: 0.04", "outer_size: 0.01")),
            "board.outer_size = 0.01: must be larger than board.inner_size (0.02)");
  EXPECT_EQ(error_of(with("position: [-0.075, -0.044]", "position: [-0.2, -0.044]")),
            "board.markers.A.position = [-0.2, -0.044]: the marker must lie on the plate "
            "(board.width x board.height)");
  EXPECT_EQ(error_of(with("position: [0.075, -0.044]", "position: [-0.06, -0.044]")),
            "board.markers.A.position and board.markers.B.position: markers overlap; centres must "
            "be at least 0.04 m apart along x or y");
  EXPECT_EQ(
      error_of(with("    D: {position: [-0.075, 0.044],  inner: blue,   outer: black}\n", "")),
      "board.markers.D: missing; this key is required");
}

TEST(Config, SinksDefaultsAndRoundTrip) {
  const Config d = default_config();
  EXPECT_EQ(d.sinks.spnav.socket, "auto");
  EXPECT_EQ(d.sinks.spnav.full_scale, 350);
  EXPECT_EQ(d.sinks.udp.host, "127.0.0.1");
  EXPECT_EQ(d.sinks.udp.port, 47800);
  EXPECT_EQ(d.sinks.udp.format, UdpFormat::json);
  Config c = d;
  c.sinks.spnav.socket = "/run/user/1000/spnav.sock";
  c.sinks.spnav.full_scale = 512;
  c.sinks.udp = {"robot.local", 9000, UdpFormat::binary};
  EXPECT_EQ(parse_config(to_yaml(c)), c);
  const Config partial = parse_config("sinks: {udp: {port: 5000}}");
  EXPECT_EQ(partial.sinks.udp.port, 5000);
  EXPECT_EQ(partial.sinks.udp.host, "127.0.0.1");
  EXPECT_EQ(partial.sinks.spnav, d.sinks.spnav);
}

TEST(Config, SinksErrors) {
  EXPECT_EQ(error_of("sinks: {udp: {port: 70000}}"),
            "sinks.udp.port = 70000: must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("sinks: {udp: {port: http}}"),
            "sinks.udp.port = \"http\": must be an integer in [1, 65535]");
  EXPECT_EQ(error_of("sinks: {udp: {format: xml}}"),
            "sinks.udp.format = \"xml\": must be one of json, binary");
  EXPECT_EQ(error_of("sinks: {udp: {host: \"\"}}"),
            "sinks.udp.host = \"\": must be a non-empty text");
  EXPECT_EQ(error_of("sinks: {udp: {hots: x}}"),
            "sinks.udp.hots: unknown key; allowed keys are host, port, format");
  EXPECT_EQ(error_of("sinks: {spnav: {socket: relative.sock}}"),
            "sinks.spnav.socket = \"relative.sock\": must be auto or an absolute path of at most "
            "107 bytes");
  EXPECT_EQ(error_of("sinks: {spnav: {socket: /" + std::string(107, 'a') + "}}")
                .rfind("sinks.spnav.socket = \"/aaa", 0),
            0u);
  EXPECT_EQ(error_of("sinks: {spnav: {full_scale: 0}}"),
            "sinks.spnav.full_scale = 0: must be an integer in [1, 32767]");
  EXPECT_EQ(error_of("sinks: [spnav]"),
            "sinks = [spnav]: must be a map with keys spnav, udp, dds, melfa");
}

TEST(Config, SyntaxErrorsNameTheLine) {
  const std::string e = error_of("camera:\n  width: [640\n");
  EXPECT_EQ(e.rfind("test.yaml: YAML syntax error at line ", 0), 0u) << e;
}

TEST(Config, UnreadableFileNamesThePath) {
  try {
    static_cast<void>(load_config("/nonexistent/markerservo.yaml"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/markerservo.yaml: cannot read this file");
  }
}

TEST(Config, RobotSection) {
  const Config d = default_config();
  EXPECT_DOUBLE_EQ(d.robot.rate_hz, 100.0);
  EXPECT_EQ(d.robot.home_deg, (std::array<double, 6>{0, 0, 45, 0, 45, 0}));
  EXPECT_EQ(d.robot, RobotSettings{});
  const Config c = parse_config("robot: {rate_hz: 50, home_deg: [0, 10, 80, 0, -60, 180]}");
  EXPECT_DOUBLE_EQ(c.robot.rate_hz, 50.0);
  EXPECT_DOUBLE_EQ(c.robot.home_deg[5], 180.0);
  EXPECT_EQ(error_of("robot: {rate_hz: 0}"), "robot.rate_hz = 0: must be a number in [1, 1000]");
  EXPECT_EQ(error_of("robot: {rate_hz: fast}"),
            "robot.rate_hz = \"fast\": must be a number in [1, 1000]");
  EXPECT_EQ(error_of("robot: {home_deg: [0, 0, 45]}"),
            "robot.home_deg = [0, 0, 45]: must be a list of 6 joint angles J1..J6 [deg]");
  EXPECT_EQ(error_of("robot: {home_deg: [0, 0, 45, 0, 130, 0]}"),
            "robot.home_deg[4] = 130: must be a number in [-120, 120]");
  EXPECT_EQ(error_of("robot: {home_deg: [0, -95, 45, 0, 45, 0]}"),
            "robot.home_deg[1] = -95: must be a number in [-92, 135]");
  EXPECT_EQ(error_of("robot: {rate: 100}"),
            "robot.rate: unknown key; allowed keys are rate_hz, home_deg");
}

TEST(Config, SinksDdsSection) {
  const DdsSinkSettings d = default_config().sinks.dds;
  EXPECT_EQ(d, DdsSinkSettings{});
  EXPECT_EQ(d.topic, "/servo_node/delta_twist_cmds");
  EXPECT_EQ(d.frame_id, "base_link");
  EXPECT_EQ(d.domain_id, 0);
  EXPECT_DOUBLE_EQ(d.rate_hz, 0.0);
  // The section and each key are optional.
  EXPECT_EQ(parse_config("sinks: {}").sinks.dds, DdsSinkSettings{});
  const Config c = parse_config("sinks: {dds: {topic: /ns/twist, domain_id: 232, rate_hz: 1}}");
  EXPECT_EQ(c.sinks.dds.topic, "/ns/twist");
  EXPECT_EQ(c.sinks.dds.frame_id, "base_link");
  EXPECT_EQ(c.sinks.dds.domain_id, 232);
  EXPECT_DOUBLE_EQ(c.sinks.dds.rate_hz, 1.0);
}

TEST(Config, SinksDdsErrors) {
  const std::string topic_rule =
      ": must be an absolute ROS 2 topic name: \"/\" and tokens of letters, digits and _ "
      "separated by single \"/\", no token starting with a digit, no trailing \"/\", at most "
      "200 characters";
  EXPECT_EQ(error_of("sinks: {dds: {topic: servo_node/delta}}"),
            "sinks.dds.topic = \"servo_node/delta\"" + topic_rule);
  EXPECT_EQ(error_of("sinks: {dds: {topic: /servo_node//delta}}"),
            "sinks.dds.topic = \"/servo_node//delta\"" + topic_rule);
  EXPECT_EQ(error_of("sinks: {dds: {topic: /servo-node/delta}}"),
            "sinks.dds.topic = \"/servo-node/delta\"" + topic_rule);
  EXPECT_EQ(error_of("sinks: {dds: {topic: /9lives}}"),
            "sinks.dds.topic = \"/9lives\"" + topic_rule);
  EXPECT_EQ(error_of("sinks: {dds: {topic: /a/}}"), "sinks.dds.topic = \"/a/\"" + topic_rule);
  EXPECT_EQ(error_of("sinks: {dds: {topic: \"\"}}"),
            "sinks.dds.topic = \"\": must be a non-empty text");
  EXPECT_EQ(error_of("sinks: {dds: {frame_id: [a]}}"),
            "sinks.dds.frame_id = [a]: must be a non-empty text");
  EXPECT_EQ(error_of("sinks: {dds: {domain_id: 233}}"),
            "sinks.dds.domain_id = 233: must be an integer in [0, 232]");
  EXPECT_EQ(error_of("sinks: {dds: {domain_id: -1}}"),
            "sinks.dds.domain_id = -1: must be an integer in [0, 232]");
  EXPECT_EQ(error_of("sinks: {dds: {domain_id: 1.5}}"),
            "sinks.dds.domain_id = 1.5: must be an integer in [0, 232]");
  EXPECT_EQ(error_of("sinks: {dds: {rate_hz: 0.5}}"),
            "sinks.dds.rate_hz = 0.5: must be 0 (every command) or a number in [1, 1000]");
  EXPECT_EQ(error_of("sinks: {dds: {rate_hz: 2000}}"),
            "sinks.dds.rate_hz = 2000: must be 0 (every command) or a number in [1, 1000]");
  EXPECT_EQ(error_of("sinks: {dds: {rate_hz: .inf}}"),
            "sinks.dds.rate_hz = .inf: must be 0 (every command) or a number in [1, 1000]");
  EXPECT_EQ(error_of("sinks: {dds: {domain: 1}}"),
            "sinks.dds.domain: unknown key; allowed keys are topic, frame_id, domain_id, rate_hz");
  EXPECT_EQ(error_of("sinks: {dds: 1}"),
            "sinks.dds = 1: must be a map with keys topic, frame_id, domain_id, rate_hz");
  EXPECT_EQ(error_of("sinks: {zmq: {}}"),
            "sinks.zmq: unknown key; allowed keys are spnav, udp, dds, melfa");
}

}  // namespace
}  // namespace markerservo
