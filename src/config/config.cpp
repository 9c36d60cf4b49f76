#include "markerservo/config/config.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "default_config_text.hpp"
#include "markerservo/core/camera_file.hpp"
#include "markerservo/core/enum_names.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/core/tag_codes.hpp"
#include "markerservo/kinematics/arm_kinematics.hpp"

namespace markerservo {
namespace {

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

/// Short one-line rendering of a node for error messages.
std::string show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    // Quote text that is not a number, so "abc" reads as text in the message.
    double number = 0;
    return YAML::convert<double>::decode(n, number) ? s : "\"" + s + "\"";
  }
  YAML::Emitter e;
  e << YAML::Flow << n;
  std::string text = e.c_str();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

[[noreturn]] void fail(const std::string& key, const YAML::Node& value, const std::string& rule) {
  throw Error(fmt::format("{} = {}: {}", key, show(value), rule));
}

/// A map node and its dotted path, which rejects keys it was not told about.
class Section {
 public:
  Section(YAML::Node node, std::string path, std::vector<std::string> allowed)
      : node_(std::move(node)), path_(std::move(path)), allowed_(std::move(allowed)) {
    // A key looked up in a const node and missing is an invalid node, whose IsMap() throws
    // yaml-cpp's InvalidNode instead of answering.
    if (!node_.IsDefined()) {
      throw Error(
          fmt::format("{}: missing; this key is required (a map with keys {})", path_, list()));
    }
    if (!node_.IsMap()) {
      fail(path_, node_, "must be a map with keys " + list());
    }
    for (const auto& kv : node_) {
      const std::string key = kv.first.Scalar();
      if (std::find(allowed_.begin(), allowed_.end(), key) == allowed_.end()) {
        throw Error(fmt::format("{}: unknown key; allowed keys are {}", join(path_, key), list()));
      }
    }
  }

  [[nodiscard]] bool has(const std::string& key) const { return node_[key].IsDefined(); }
  [[nodiscard]] YAML::Node raw(const std::string& key) const { return node_[key]; }
  [[nodiscard]] std::string key(const std::string& k) const { return join(path_, k); }

  [[nodiscard]] Section section(const std::string& k, std::vector<std::string> allowed) const {
    return {node_[k], key(k), std::move(allowed)};
  }

  [[nodiscard]] YAML::Node required(const std::string& k) const {
    if (!has(k)) throw Error(fmt::format("{}: missing; this key is required", key(k)));
    return node_[k];
  }

  /// A real number in [lo, hi] (or (lo, hi] when lo_open).
  double number(const std::string& k, double fallback, double lo, double hi,
                bool lo_open = false) const {
    if (!has(k)) return fallback;
    return to_number(node_[k], key(k), lo, hi, lo_open);
  }

  int integer(const std::string& k, int fallback, int lo, int hi) const {
    if (!has(k)) return fallback;
    return to_integer(node_[k], key(k), lo, hi);
  }

  /// One of E's names (its table in enum_names.hpp), read into E.
  template <NamedEnum E>
  E choice(const std::string& k, E fallback) const {
    if (!has(k)) return fallback;
    const YAML::Node n = node_[k];
    const std::string rule = "must be one of " + enum_names_text<E>();
    if (!n.IsScalar()) fail(key(k), n, rule);
    const std::optional<E> value = parse_enum<E>(n.Scalar());
    if (!value) fail(key(k), n, rule);
    return *value;
  }

  bool flag(const std::string& k, bool fallback) const {
    if (!has(k)) return fallback;
    const YAML::Node n = node_[k];
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail(key(k), n, "must be true or false");
    return v;
  }

  /// A list of exactly N real numbers, each in [lo, hi].
  template <std::size_t N>
  std::array<double, N> numbers(const std::string& k, const std::array<double, N>& fallback,
                                double lo, double hi) const {
    if (!has(k)) return fallback;
    const YAML::Node n = node_[k];
    const std::string rule = fmt::format("must be a list of {} numbers in [{}, {}]", N, lo, hi);
    if (!n.IsSequence() || n.size() != N) fail(key(k), n, rule);
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      double v = 0;
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v) || !std::isfinite(v) ||
          v < lo || v > hi) {
        fail(key(k), n, rule);
      }
      out[i] = v;
    }
    return out;
  }

  std::string text(const std::string& k, const std::string& fallback) const {
    if (!has(k)) return fallback;
    const YAML::Node n = node_[k];
    if (!n.IsScalar() || n.Scalar().empty()) fail(key(k), n, "must be a non-empty text");
    return n.Scalar();
  }

  static double to_number(const YAML::Node& n, const std::string& key, double lo, double hi,
                          bool lo_open) {
    const std::string rule =
        fmt::format("must be a number in {}{}, {}]", lo_open ? "(" : "[", lo, hi);
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      fail(key, n, rule);
    }
    if (v > hi || v < lo || (lo_open && v == lo)) fail(key, n, rule);
    return v;
  }

  static int to_integer(const YAML::Node& n, const std::string& key, int lo, int hi) {
    const std::string rule = fmt::format("must be an integer in [{}, {}]", lo, hi);
    long long v = 0;
    if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v)) fail(key, n, rule);
    if (v < lo || v > hi) fail(key, n, rule);
    return static_cast<int>(v);
  }

 private:
  [[nodiscard]] std::string list() const { return fmt::format("{}", fmt::join(allowed_, ", ")); }

  YAML::Node node_;
  std::string path_;
  std::vector<std::string> allowed_;
};

Rgb read_rgb(const YAML::Node& n, const std::string& key) {
  Rgb c;
  if (!n.IsScalar() || !parse_hex_rgb(n.Scalar(), c)) {
    fail(key, n, "must be an sRGB colour written \"#rrggbb\"");
  }
  return c;
}

std::array<int, 2> read_pair(const YAML::Node& n, const std::string& key, int hi) {
  const std::string rule = fmt::format("must be a pair [low, high] of integers in [0, {}]", hi);
  if (!n.IsSequence() || n.size() != 2) fail(key, n, rule);
  std::array<int, 2> out{};
  for (std::size_t i = 0; i < 2; ++i) {
    long long v = 0;
    if (!n[i].IsScalar() || !YAML::convert<long long>::decode(n[i], v) || v < 0 || v > hi) {
      fail(key, n, rule);
    }
    out[i] = static_cast<int>(v);
  }
  return out;
}

CameraModel read_camera(const Section& s, const std::filesystem::path& base_dir) {
  if (s.has("calibration_file")) {
    for (const char* k : {"width", "height", "hfov_deg", "fx", "fy", "cx", "cy", "distortion"}) {
      if (s.has(k)) {
        throw Error(
            fmt::format("{}: give either {} or the size, intrinsics and distortion, not "
                        "both (the file holds them)",
                        s.key(k), s.key("calibration_file")));
      }
    }
    const YAML::Node n = s.raw("calibration_file");
    if (!n.IsScalar() || n.Scalar().empty()) {
      fail(s.key("calibration_file"), n, "must be the path of a calibration file");
    }
    std::filesystem::path file = n.Scalar();
    if (file.is_relative() && !base_dir.empty()) file = base_dir / file;
    try {
      return read_camera_file(file);
    } catch (const Error& e) {
      throw Error(fmt::format("{}: {}", s.key("calibration_file"), e.what()));
    }
  }
  const int width = s.integer("width", 640, 16, 8192);
  const int height = s.integer("height", 480, 16, 8192);
  const bool has_fov = s.has("hfov_deg");
  const bool has_f = s.has("fx") || s.has("fy") || s.has("cx") || s.has("cy");
  if (has_fov && has_f) {
    throw Error(
        fmt::format("{}: give either hfov_deg or fx, fy, cx, cy, not both", s.key("hfov_deg")));
  }
  CameraModel cam;
  if (has_f) {
    cam.width = width;
    cam.height = height;
    for (const char* k : {"fx", "fy", "cx", "cy"}) static_cast<void>(s.required(k));
    cam.fx = s.number("fx", 0, 0, 1e6, true);
    cam.fy = s.number("fy", 0, 0, 1e6, true);
    cam.cx = s.number("cx", 0, -0.5, width - 0.5);
    cam.cy = s.number("cy", 0, -0.5, height - 0.5);
  } else {
    cam = CameraModel::from_fov(width, height, s.number("hfov_deg", 60.0, 1.0, 170.0));
  }
  if (s.has("distortion")) {
    const YAML::Node d = s.raw("distortion");
    const std::string rule = "must be a list of 5 numbers k1, k2, p1, p2, k3 in [-10, 10]";
    if (!d.IsSequence() || d.size() != 5) fail(s.key("distortion"), d, rule);
    for (std::size_t i = 0; i < 5; ++i) {
      cam.distortion[i] =
          Section::to_number(d[i], fmt::format("{}[{}]", s.key("distortion"), i), -10, 10, false);
    }
  }
  return cam;
}

std::vector<Colour> read_colours(const YAML::Node& n) {
  if (!n.IsMap() || n.size() == 0) fail("colours", n, "must be a map of colour names");
  std::vector<Colour> out;
  for (const auto& kv : n) {
    const std::string name = kv.first.Scalar();
    const Section s(kv.second, "colours." + name, {"print", "h", "s", "v"});
    Colour c;
    c.name = name;
    c.print = read_rgb(s.required("print"), s.key("print"));
    const auto h = read_pair(s.required("h"), s.key("h"), 180);
    const auto sat = read_pair(s.required("s"), s.key("s"), 255);
    const auto val = read_pair(s.required("v"), s.key("v"), 255);
    if (sat[0] > sat[1]) fail(s.key("s"), s.raw("s"), "low must not exceed high");
    if (val[0] > val[1]) fail(s.key("v"), s.raw("v"), "low must not exceed high");
    c.hsv = {h[0], h[1], sat[0], sat[1], val[0], val[1]};
    out.push_back(c);
  }
  return out;
}

CameraControls read_camera_controls(const Section& s) {
  CameraControls c;
  if (s.has("auto_exposure")) c.auto_exposure = s.flag("auto_exposure", false);
  if (s.has("exposure")) c.exposure = s.number("exposure", 0, 0.0, 100000.0);
  if (s.has("gain")) c.gain = s.number("gain", 0, 0.0, 100000.0);
  if (s.has("auto_white_balance")) c.auto_white_balance = s.flag("auto_white_balance", false);
  if (s.has("white_balance_k")) c.white_balance_k = s.number("white_balance_k", 0, 1000, 15000);
  if (s.has("autofocus")) c.autofocus = s.flag("autofocus", false);
  if (s.has("focus")) c.focus = s.number("focus", 0, 0.0, 100000.0);
  // A manual value beside its automatic mode switched on would be refused by the driver.
  const auto clash = [&](const char* value, const char* automatic, const std::optional<bool>& on) {
    if (s.has(value) && on && *on) {
      throw Error(
          fmt::format("{} = {}: needs {} = false (the driver refuses a manual value "
                      "while its automatic mode is on)",
                      s.key(value), show(s.raw(value)), s.key(automatic)));
    }
  };
  clash("exposure", "auto_exposure", c.auto_exposure);
  clash("white_balance_k", "auto_white_balance", c.auto_white_balance);
  clash("focus", "autofocus", c.autofocus);
  return c;
}

/// A tag board's tags (aruco, apriltag): its codes (an aruco board's dictionary, an apriltag
/// board's family), each marker's id, one of the codes and each once. The tag's side is
/// board.outer_size; inner_size is its code inside the black border (tag_code_cells).
void read_tag_markers(const Section& s, BoardModel& b) {
  const std::string kind(enum_name(b.kind));
  for (const char* k : {"inner_size", "filter_size"}) {
    if (s.has(k)) {
      fail(s.key(k), s.raw(k),
           fmt::format("not used by an {} board (board.outer_size is the tag's side)", kind));
    }
  }
  const bool april = b.kind == BoardKind::apriltag;
  const char* other = april ? "dictionary" : "family";
  if (s.has(other)) {
    fail(s.key(other), s.raw(other),
         fmt::format("needs board.kind = {}", april ? "aruco" : "apriltag"));
  }
  if (april) {
    b.family = s.choice("family", b.family);
  } else {
    b.dictionary = s.choice("dictionary", b.dictionary);
  }
  b.outer_size = s.number("outer_size", 0.04, 0.0, 1.0, true);
  b.inner_size = b.outer_size * tag_code_cells(b) / tag_cells_across(b);
  b.filter_size = 0;
  const int codes = tag_code_count(b);
  const Section markers = s.section("markers", {"A", "B", "C", "D"});
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string name(1, kMarkerNames[i]);
    const Section m(markers.required(name), markers.key(name), {"position", "id"});
    static_cast<void>(m.required("id"));
    MarkerSpec& spec = b.markers[i];
    spec.name = kMarkerNames[i];
    spec.id = m.integer("id", -1, 0, codes - 1);
    for (std::size_t j = 0; j < i; ++j) {
      if (b.markers[j].id == spec.id) {
        fail(m.key("id"), m.raw("id"),
             fmt::format("board.markers.{}.id is the same; each tag needs its own id",
                         kMarkerNames[j]));
      }
    }
  }
}

/// A colour board's squares: sizes, and each marker's colours.
void read_colour_markers(const Section& s, BoardModel& b) {
  b.inner_size = s.number("inner_size", 0.02, 0.0, 1.0, true);
  b.outer_size = s.number("outer_size", 0.04, 0.0, 1.0, true);
  b.filter_size = s.number("filter_size", 0.0, 0.0, 1.0);
  if (b.outer_size <= b.inner_size) {
    fail(s.key("outer_size"), s.raw("outer_size"),
         fmt::format("must be larger than board.inner_size ({})", b.inner_size));
  }
  if (b.filter_size > 0 && b.filter_size <= b.outer_size) {
    fail(s.key("filter_size"), s.raw("filter_size"),
         fmt::format("must be 0 (no filter) or larger than board.outer_size ({})", b.outer_size));
  }
  const Section markers = s.section("markers", {"A", "B", "C", "D"});
  std::vector<std::string> names;
  for (const Colour& c : b.colours) names.push_back(c.name);
  const std::string defined = fmt::format("{}", fmt::join(names, ", "));
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string id(1, kMarkerNames[i]);
    const Section m(markers.required(id), markers.key(id),
                    {"position", "inner", "outer", "filter"});
    MarkerSpec& spec = b.markers[i];
    spec.name = kMarkerNames[i];
    auto colour_name = [&](const std::string& k) {
      const YAML::Node n = m.required(k);
      if (!n.IsScalar() || std::find(names.begin(), names.end(), n.Scalar()) == names.end()) {
        fail(m.key(k), n, "must name a colour defined in `colours` (" + defined + ")");
      }
      return n.Scalar();
    };
    spec.inner = colour_name("inner");
    spec.outer = colour_name("outer");
    if (spec.inner == spec.outer) {
      fail(m.key("outer"), m.raw("outer"), "must differ from the inner colour");
    }
    if (m.has("filter")) {
      if (b.filter_size <= 0) {
        fail(m.key("filter"), m.raw("filter"), "needs board.filter_size > 0");
      }
      spec.filter = colour_name("filter");
    } else if (b.filter_size > 0) {
      throw Error(fmt::format("{}: missing; required when board.filter_size > 0", m.key("filter")));
    }
  }
}

/// Each marker's place on the plate, apart from the others (either kind of board).
void check_marker_places(const Section& s, BoardModel& b) {
  const Section markers = s.section("markers", {"A", "B", "C", "D"});
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string id(1, kMarkerNames[i]);
    const YAML::Node node = markers.raw(id);
    const std::string key = markers.key(id) + ".position";
    if (!node["position"].IsDefined()) throw Error(key + ": missing; this key is required");
    const YAML::Node p = node["position"];
    MarkerSpec& spec = b.markers[i];
    const std::string rule = "must be a pair [x, y] of numbers in [-1, 1] (metres)";
    if (!p.IsSequence() || p.size() != 2) fail(key, p, rule);
    spec.position = {Section::to_number(p[0], key + "[0]", -1, 1, false),
                     Section::to_number(p[1], key + "[1]", -1, 1, false)};
    const double half = 0.5 * b.marker_extent();
    if (std::abs(spec.position.x()) + half > 0.5 * b.width + 1e-9 ||
        std::abs(spec.position.y()) + half > 0.5 * b.height + 1e-9) {
      fail(key, p, "the marker must lie on the plate (board.width x board.height)");
    }
  }
  // Markers must not overlap, or the board cannot be printed.
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = i + 1; j < 4; ++j) {
      const Eigen::Vector2d d = b.markers[i].position - b.markers[j].position;
      if (d.cwiseAbs().maxCoeff() < b.marker_extent()) {
        throw Error(
            fmt::format("board.markers.{}.position and board.markers.{}.position: markers "
                        "overlap; centres must be at least {} m apart along x or y",
                        kMarkerNames[i], kMarkerNames[j], b.marker_extent()));
      }
    }
  }
}

BoardModel read_board(const Section& s, std::vector<Colour> colours) {
  BoardModel b;
  b.colours = std::move(colours);
  b.kind = s.choice("kind", b.kind);
  b.name = s.text("name", "default");
  b.width = s.number("width", 0.21, 0.0, 2.0, true);
  b.height = s.number("height", 0.148, 0.0, 2.0, true);
  if (s.has("plate")) b.plate = read_rgb(s.raw("plate"), s.key("plate"));
  if (is_tag_board(b.kind)) {
    read_tag_markers(s, b);
  } else {
    if (s.has("dictionary")) {
      fail(s.key("dictionary"), s.raw("dictionary"), "needs board.kind = aruco");
    }
    if (s.has("family")) fail(s.key("family"), s.raw("family"), "needs board.kind = apriltag");
    read_colour_markers(s, b);
  }
  check_marker_places(s, b);
  return b;
}

ClassifierSettings read_detector(const Section& s) {
  ClassifierSettings c;
  c.adaptation = s.choice("colour_adaptation", c.adaptation);
  c.adaptation_rate = s.number("adaptation_rate", c.adaptation_rate, 0.0, 1.0, true);
  c.max_gain = s.number("max_gain", c.max_gain, 1.0, 64.0);
  return c;
}

ServoSettings read_servo(const Section& s) {
  ServoSettings c;
  c.law = s.choice("law", c.law);
  c.interaction = s.choice("interaction", c.interaction);
  c.depth = s.choice("depth", c.depth);
  c.constant_depth = s.number("constant_depth", c.constant_depth, 0.0, 100.0, true);
  c.gain_linear = s.number("gain_linear", c.gain_linear, 0.0, 100.0, true);
  c.gain_angular = s.number("gain_angular", c.gain_angular, 0.0, 100.0, true);
  c.dead_zone_linear = s.number("dead_zone_linear", c.dead_zone_linear, 0.0, 1.0);
  c.dead_zone_angular = s.number("dead_zone_angular", c.dead_zone_angular, 0.0, 3.14);
  c.arm_frames = s.integer("arm_frames", c.arm_frames, 1, 300);
  c.noise_px = s.number("noise_px", c.noise_px, 0.0, 10.0);
  c.start_sigmas = s.number("start_sigmas", c.start_sigmas, 0.0, 100.0);
  c.stop_sigmas = s.number("stop_sigmas", c.stop_sigmas, 0.0, 100.0);
  c.smooth_min_cutoff_hz = s.number("smooth_min_cutoff_hz", c.smooth_min_cutoff_hz, 0.0, 1000.0);
  c.smooth_beta = s.number("smooth_beta", c.smooth_beta, 0.0, 1000.0);
  c.smooth_d_cutoff_hz = s.number("smooth_d_cutoff_hz", c.smooth_d_cutoff_hz, 0.01, 1000.0);
  c.frame_rate_hz = s.number("frame_rate_hz", c.frame_rate_hz, 1.0, 1000.0);
  if (c.stop_sigmas > c.start_sigmas) {
    throw Error(fmt::format("servo.stop_sigmas = {}: must be <= servo.start_sigmas ({})",
                            c.stop_sigmas, c.start_sigmas));
  }
  c.sensitivity = s.numbers<6>("sensitivity", c.sensitivity, 0.0, 100.0);
  c.normalise = s.flag("normalise", c.normalise);
  return c;
}

LimitsSettings read_limits(const Section& s) {
  LimitsSettings c;
  c.linear_speed = s.number("linear_speed", c.linear_speed, 0.0, 10.0, true);
  c.angular_speed = s.number("angular_speed", c.angular_speed, 0.0, 10.0, true);
  c.linear_accel = s.number("linear_accel", c.linear_accel, 0.0, 100.0, true);
  c.angular_accel = s.number("angular_accel", c.angular_accel, 0.0, 100.0, true);
  c.watchdog_ms = s.number("watchdog_ms", c.watchdog_ms, 1.0, 10000.0);
  return c;
}

AxesSettings read_axes(const Section& s) {
  AxesSettings c;
  if (!s.has("map")) return c;
  const YAML::Node n = s.raw("map");
  const std::string rule =
      "must be a list of 6 signed camera axes (x, y, z, rx, ry, rz, each optionally with - or +), "
      "naming each of x, y, z once and each of rx, ry, rz once";
  if (!n.IsSequence() || n.size() != 6) fail(s.key("map"), n, rule);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < 6; ++i) {
    if (!n[i].IsScalar()) fail(s.key("map"), n, rule);
    std::string a = n[i].Scalar();
    const std::string bare = (!a.empty() && (a[0] == '-' || a[0] == '+')) ? a.substr(1) : a;
    const bool linear = bare == "x" || bare == "y" || bare == "z";
    const bool angular = bare == "rx" || bare == "ry" || bare == "rz";
    // Robot linear axes take camera linear axes, angular take angular.
    if ((i < 3 && !linear) || (i >= 3 && !angular) || !seen.insert(bare).second) {
      fail(s.key("map"), n, rule);
    }
    if (a[0] == '+') a = bare;
    c.map[i] = a;
  }
  return c;
}

RobotSettings read_robot(const Section& s) {
  RobotSettings c;
  c.rate_hz = s.number("rate_hz", c.rate_hz, 1.0, 1000.0);
  if (s.has("home_deg")) {
    const YAML::Node n = s.raw("home_deg");
    if (!n.IsSequence() || n.size() != 6) {
      fail(s.key("home_deg"), n, "must be a list of 6 joint angles J1..J6 [deg]");
    }
    // The simulated arm's joint limits (docs/simulated-arm.md).
    const ArmKinematics arm = ArmKinematics::rv6s();
    for (std::size_t i = 0; i < 6; ++i) {
      const DhJoint& j = arm.joints()[i];
      const double to_deg = 180.0 / std::numbers::pi;
      c.home_deg[i] =
          Section::to_number(n[i], fmt::format("{}[{}]", s.key("home_deg"), i),
                             std::round(j.q_min * to_deg), std::round(j.q_max * to_deg), false);
    }
  }
  return c;
}

SpnavSinkSettings read_spnav_sink(const Section& s) {
  SpnavSinkSettings c;
  if (s.has("socket")) {
    const YAML::Node n = s.raw("socket");
    const std::string rule = "must be auto or an absolute path of at most 107 bytes";
    // 107: sockaddr_un's sun_path holds 108 bytes with the terminating zero.
    if (!n.IsScalar() || (n.Scalar() != "auto" && (n.Scalar().empty() || n.Scalar()[0] != '/' ||
                                                   n.Scalar().size() > 107))) {
      fail(s.key("socket"), n, rule);
    }
    c.socket = n.Scalar();
  }
  c.full_scale = s.integer("full_scale", c.full_scale, 1, 32767);
  return c;
}

UdpSinkSettings read_udp_sink(const Section& s) {
  UdpSinkSettings c;
  c.host = s.text("host", c.host);
  c.port = s.integer("port", c.port, 1, 65535);
  c.format = s.choice("format", c.format);
  return c;
}

DdsSinkSettings read_sinks_dds(const Section& s) {
  DdsSinkSettings c;
  c.topic = s.text("topic", c.topic);
  if (!is_ros_topic_name(c.topic)) fail(s.key("topic"), s.raw("topic"), ros_topic_name_rule());
  c.frame_id = s.text("frame_id", c.frame_id);
  c.domain_id = s.integer("domain_id", c.domain_id, 0, kMaxDdsDomainId);
  if (s.has("rate_hz")) {
    const YAML::Node n = s.raw("rate_hz");
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v) ||
        !(v == 0 || (v >= 1 && v <= 1000))) {
      fail(s.key("rate_hz"), n, kDdsRateRule);
    }
    c.rate_hz = v;
  }
  return c;
}

MelfaSinkSettings read_melfa(const Section& s) {
  MelfaSinkSettings c;
  c.host = s.text("host", c.host);
  c.port = s.integer("port", c.port, 1, 65535);
  if (s.has("cycle_ms")) {
    // 7.11 (CR750/CR751, CR800-Q) and 3.5 (CR800-R, CR800-D) are the known cycles; other
    // values are allowed for controllers not in the notes.
    c.cycle_ms = Section::to_number(s.raw("cycle_ms"), s.key("cycle_ms"), 1.0, 50.0, false);
  }
  c.reply_timeout_cycles = s.number("reply_timeout_cycles", c.reply_timeout_cycles, 1.0, 100.0);
  c.max_missed = s.integer("max_missed", c.max_missed, 1, 10000);
  c.filter_ms = s.number("filter_ms", c.filter_ms, 0.0, 1000.0);
  c.command_timeout_ms = s.number("command_timeout_ms", c.command_timeout_ms, 1.0, 10000.0);
  c.max_deviation_mm = s.number("max_deviation_mm", c.max_deviation_mm, 0.0, 1000.0, true);
  c.max_deviation_deg = s.number("max_deviation_deg", c.max_deviation_deg, 0.0, 180.0, true);
  return c;
}

SinksSettings read_sinks(const Section& s) {
  SinksSettings c;
  if (s.has("spnav")) c.spnav = read_spnav_sink(s.section("spnav", {"socket", "full_scale"}));
  if (s.has("udp")) c.udp = read_udp_sink(s.section("udp", {"host", "port", "format"}));
  // Each sink's entry is optional; what is left out takes the defaults.
  if (s.has("dds")) {
    c.dds = read_sinks_dds(s.section("dds", {"topic", "frame_id", "domain_id", "rate_hz"}));
  }
  if (s.has("melfa")) {
    c.melfa = read_melfa(s.section(
        "melfa", {"host", "port", "cycle_ms", "reply_timeout_cycles", "max_missed", "filter_ms",
                  "command_timeout_ms", "max_deviation_mm", "max_deviation_deg"}));
  }
  return c;
}

void emit_melfa(YAML::Emitter& e, const MelfaSinkSettings& m) {
  e << YAML::Key << "melfa" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "host" << YAML::Value << m.host;
  e << YAML::Key << "port" << YAML::Value << m.port;
  e << YAML::Key << "cycle_ms" << YAML::Value << m.cycle_ms;
  e << YAML::Key << "reply_timeout_cycles" << YAML::Value << m.reply_timeout_cycles;
  e << YAML::Key << "max_missed" << YAML::Value << m.max_missed;
  e << YAML::Key << "filter_ms" << YAML::Value << m.filter_ms;
  e << YAML::Key << "command_timeout_ms" << YAML::Value << m.command_timeout_ms;
  e << YAML::Key << "max_deviation_mm" << YAML::Value << m.max_deviation_mm;
  e << YAML::Key << "max_deviation_deg" << YAML::Value << m.max_deviation_deg;
  e << YAML::EndMap;
}

}  // namespace

Config parse_config(const std::string& yaml_text, const std::string& origin,
                    const std::filesystem::path& base_dir) try {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw Error(fmt::format("{}: YAML syntax error at line {}, column {}: {}", origin,
                            e.mark.line + 1, e.mark.column + 1, e.msg));
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  const Section top(
      root, "",
      {"camera", "colours", "board", "detector", "servo", "limits", "axes", "robot", "sinks"});
  auto sub = [&](const char* key, std::vector<std::string> allowed) {
    return Section(top.has(key) ? top.raw(key) : YAML::Node(YAML::NodeType::Map), key,
                   std::move(allowed));
  };
  Config c;
  const Section camera =
      sub("camera", {"width", "height", "hfov_deg", "fx", "fy", "cx", "cy", "distortion",
                     "calibration_file", "auto_exposure", "exposure", "gain", "auto_white_balance",
                     "white_balance_k", "autofocus", "focus"});
  c.camera = read_camera(camera, base_dir);
  c.capture = read_camera_controls(camera);
  const Section board =
      sub("board", {"kind", "dictionary", "family", "name", "width", "height", "plate",
                    "inner_size", "outer_size", "filter_size", "markers"});
  // A colour board names colours; a tag board's tags are ink on the plate.
  const bool tags = is_tag_board(board.choice("kind", BoardKind::colour));
  if (top.has("colours") != top.has("board") && !(tags && top.has("board"))) {
    throw Error(fmt::format("{}: give `colours` and `board` together (the board names colours)",
                            top.has("board") ? "colours" : "board"));
  }
  if (top.has("board")) {
    c.board = read_board(
        board, top.has("colours") ? read_colours(top.raw("colours")) : std::vector<Colour>{});
  } else {
    c.board = default_config().board;
  }
  c.detector = read_detector(sub("detector", {"colour_adaptation", "adaptation_rate", "max_gain"}));
  c.servo = read_servo(
      sub("servo", {"law", "interaction", "depth", "constant_depth", "gain_linear", "gain_angular",
                    "dead_zone_linear", "dead_zone_angular", "arm_frames", "noise_px",
                    "start_sigmas", "stop_sigmas", "smooth_min_cutoff_hz", "smooth_beta",
                    "smooth_d_cutoff_hz", "frame_rate_hz", "sensitivity", "normalise"}));
  c.limits = read_limits(sub(
      "limits", {"linear_speed", "angular_speed", "linear_accel", "angular_accel", "watchdog_ms"}));
  c.axes = read_axes(sub("axes", {"map"}));
  c.robot = read_robot(sub("robot", {"rate_hz", "home_deg"}));
  c.sinks = read_sinks(sub("sinks", {"spnav", "udp", "dds", "melfa"}));
  return c;
} catch (const YAML::Exception& e) {
  // The readers above check every node they use; this only keeps a case they missed an
  // Error (exit 2) instead of a crash of the caller.
  throw Error(fmt::format("{}: cannot read the configuration: {}", origin, e.what()));
}

Config load_config(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw Error(fmt::format("{}: cannot read this file", path.string()));
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path.string(), path.parent_path());
}

Config default_config() {
  static const Config c = parse_config(kDefaultConfigText, "built-in default config");
  return c;
}

std::string to_yaml(const Config& c) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "width" << YAML::Value << c.camera.width;
  e << YAML::Key << "height" << YAML::Value << c.camera.height;
  e << YAML::Key << "fx" << YAML::Value << c.camera.fx;
  e << YAML::Key << "fy" << YAML::Value << c.camera.fy;
  e << YAML::Key << "cx" << YAML::Value << c.camera.cx;
  e << YAML::Key << "cy" << YAML::Value << c.camera.cy;
  e << YAML::Key << "distortion" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double k : c.camera.distortion) e << k;
  e << YAML::EndSeq;
  const CameraControls& cc = c.capture;
  if (cc.auto_exposure) e << YAML::Key << "auto_exposure" << YAML::Value << *cc.auto_exposure;
  if (cc.exposure) e << YAML::Key << "exposure" << YAML::Value << *cc.exposure;
  if (cc.gain) e << YAML::Key << "gain" << YAML::Value << *cc.gain;
  if (cc.auto_white_balance) {
    e << YAML::Key << "auto_white_balance" << YAML::Value << *cc.auto_white_balance;
  }
  if (cc.white_balance_k) e << YAML::Key << "white_balance_k" << YAML::Value << *cc.white_balance_k;
  if (cc.autofocus) e << YAML::Key << "autofocus" << YAML::Value << *cc.autofocus;
  if (cc.focus) e << YAML::Key << "focus" << YAML::Value << *cc.focus;
  e << YAML::EndMap;

  if (!c.board.colours.empty()) e << YAML::Key << "colours" << YAML::Value << YAML::BeginMap;
  for (const Colour& col : c.board.colours) {
    e << YAML::Key << col.name << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "print" << YAML::Value << to_hex(col.print);
    e << YAML::Key << "h" << YAML::Value << YAML::Flow
      << std::vector<int>{col.hsv.h_lo, col.hsv.h_hi};
    e << YAML::Key << "s" << YAML::Value << YAML::Flow
      << std::vector<int>{col.hsv.s_lo, col.hsv.s_hi};
    e << YAML::Key << "v" << YAML::Value << YAML::Flow
      << std::vector<int>{col.hsv.v_lo, col.hsv.v_hi};
    e << YAML::EndMap;
  }
  if (!c.board.colours.empty()) e << YAML::EndMap;

  const BoardModel& b = c.board;
  const bool tags = is_tag_board(b.kind);
  e << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
  if (tags) e << YAML::Key << "kind" << YAML::Value << std::string(enum_name(b.kind));
  if (b.kind == BoardKind::aruco) {
    e << YAML::Key << "dictionary" << YAML::Value << std::string(enum_name(b.dictionary));
  }
  if (b.kind == BoardKind::apriltag) {
    e << YAML::Key << "family" << YAML::Value << std::string(enum_name(b.family));
  }
  e << YAML::Key << "name" << YAML::Value << b.name;
  e << YAML::Key << "width" << YAML::Value << b.width;
  e << YAML::Key << "height" << YAML::Value << b.height;
  e << YAML::Key << "plate" << YAML::Value << to_hex(b.plate);
  if (!tags) e << YAML::Key << "inner_size" << YAML::Value << b.inner_size;
  e << YAML::Key << "outer_size" << YAML::Value << b.outer_size;
  if (!tags) e << YAML::Key << "filter_size" << YAML::Value << b.filter_size;
  e << YAML::Key << "markers" << YAML::Value << YAML::BeginMap;
  for (const MarkerSpec& m : b.markers) {
    e << YAML::Key << std::string(1, m.name) << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "position" << YAML::Value << YAML::Flow
      << std::vector<double>{m.position.x(), m.position.y()};
    if (tags) {
      e << YAML::Key << "id" << YAML::Value << m.id;
    } else {
      e << YAML::Key << "inner" << YAML::Value << m.inner;
      e << YAML::Key << "outer" << YAML::Value << m.outer;
    }
    if (m.filter) e << YAML::Key << "filter" << YAML::Value << *m.filter;
    e << YAML::EndMap;
  }
  e << YAML::EndMap << YAML::EndMap;

  e << YAML::Key << "detector" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "colour_adaptation" << YAML::Value
    << std::string(enum_name(c.detector.adaptation));
  e << YAML::Key << "adaptation_rate" << YAML::Value << c.detector.adaptation_rate;
  e << YAML::Key << "max_gain" << YAML::Value << c.detector.max_gain;
  e << YAML::EndMap;

  e << YAML::Key << "servo" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "law" << YAML::Value << std::string(enum_name(c.servo.law));
  e << YAML::Key << "interaction" << YAML::Value << std::string(enum_name(c.servo.interaction));
  e << YAML::Key << "depth" << YAML::Value << std::string(enum_name(c.servo.depth));
  e << YAML::Key << "constant_depth" << YAML::Value << c.servo.constant_depth;
  e << YAML::Key << "gain_linear" << YAML::Value << c.servo.gain_linear;
  e << YAML::Key << "gain_angular" << YAML::Value << c.servo.gain_angular;
  e << YAML::Key << "dead_zone_linear" << YAML::Value << c.servo.dead_zone_linear;
  e << YAML::Key << "dead_zone_angular" << YAML::Value << c.servo.dead_zone_angular;
  e << YAML::Key << "arm_frames" << YAML::Value << c.servo.arm_frames;
  e << YAML::Key << "noise_px" << YAML::Value << c.servo.noise_px;
  e << YAML::Key << "start_sigmas" << YAML::Value << c.servo.start_sigmas;
  e << YAML::Key << "stop_sigmas" << YAML::Value << c.servo.stop_sigmas;
  e << YAML::Key << "smooth_min_cutoff_hz" << YAML::Value << c.servo.smooth_min_cutoff_hz;
  e << YAML::Key << "smooth_beta" << YAML::Value << c.servo.smooth_beta;
  e << YAML::Key << "smooth_d_cutoff_hz" << YAML::Value << c.servo.smooth_d_cutoff_hz;
  e << YAML::Key << "frame_rate_hz" << YAML::Value << c.servo.frame_rate_hz;
  e << YAML::Key << "sensitivity" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double k : c.servo.sensitivity) e << k;
  e << YAML::EndSeq;
  e << YAML::Key << "normalise" << YAML::Value << c.servo.normalise;
  e << YAML::EndMap;

  e << YAML::Key << "limits" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "linear_speed" << YAML::Value << c.limits.linear_speed;
  e << YAML::Key << "angular_speed" << YAML::Value << c.limits.angular_speed;
  e << YAML::Key << "linear_accel" << YAML::Value << c.limits.linear_accel;
  e << YAML::Key << "angular_accel" << YAML::Value << c.limits.angular_accel;
  e << YAML::Key << "watchdog_ms" << YAML::Value << c.limits.watchdog_ms;
  e << YAML::EndMap;

  e << YAML::Key << "axes" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "map" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (const std::string& a : c.axes.map) e << a;
  e << YAML::EndSeq << YAML::EndMap;

  e << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "rate_hz" << YAML::Value << c.robot.rate_hz;
  e << YAML::Key << "home_deg" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double a : c.robot.home_deg) e << a;
  e << YAML::EndSeq << YAML::EndMap;
  e << YAML::Key << "sinks" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "spnav" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "socket" << YAML::Value << c.sinks.spnav.socket;
  e << YAML::Key << "full_scale" << YAML::Value << c.sinks.spnav.full_scale;
  e << YAML::EndMap;
  e << YAML::Key << "udp" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "host" << YAML::Value << c.sinks.udp.host;
  e << YAML::Key << "port" << YAML::Value << c.sinks.udp.port;
  e << YAML::Key << "format" << YAML::Value << std::string(enum_name(c.sinks.udp.format));
  e << YAML::EndMap;
  e << YAML::Key << "dds" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "topic" << YAML::Value << c.sinks.dds.topic;
  e << YAML::Key << "frame_id" << YAML::Value << c.sinks.dds.frame_id;
  e << YAML::Key << "domain_id" << YAML::Value << c.sinks.dds.domain_id;
  e << YAML::Key << "rate_hz" << YAML::Value << c.sinks.dds.rate_hz;
  e << YAML::EndMap;
  emit_melfa(e, c.sinks.melfa);
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace markerservo
