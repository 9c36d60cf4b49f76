#include "markerservo/synth/scenario.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <random>
#include <utility>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

/// 0 -> 1 -> 0 -> -1 -> 0 over tau in [0, 1], with zero slope at the ends and the middle.
double out_and_back(double tau) {
  const double s = std::sin(2.0 * kPi * tau);
  return tau < 0.5 ? s * s : -s * s;
}

/// 0 -> 1 -> 0 over tau in [0, 1], smooth.
double bump(double tau) {
  const double s = std::sin(kPi * tau);
  return s * s;
}

/// 0 -> 1 over tau in [0, 1], smooth.
double ramp(double tau) {
  const double c = std::clamp(tau, 0.0, 1.0);
  return 0.5 - 0.5 * std::cos(kPi * c);
}

Vector6d axis(int i, double value) {
  Vector6d d = Vector6d::Zero();
  d[i] = value;
  return d;
}

HandState grip() { return {}; }

using Segment = Scenario::Segment;

Segment still(const std::string& phase, double duration) {
  return {phase, duration, [](double) { return Vector6d::Zero().eval(); },
          [](double) { return grip(); }};
}

/// Axis i out to +amplitude, back, out to -amplitude and back.
Segment single_axis(const std::string& phase, int i, double amplitude, double duration) {
  return {phase, duration,
          [=](double t) { return axis(i, amplitude * out_and_back(t / duration)); },
          [](double) { return grip(); }};
}

/// A fast sinusoidal shake of axis i at `hz`, eased in and out.
Segment shake(const std::string& phase, int i, double amplitude, double hz, double duration) {
  return {phase, duration,
          [=](double t) {
            const double envelope = std::min({1.0, t / 0.3, (duration - t) / 0.3});
            return axis(i, amplitude * std::max(0.0, envelope) * std::sin(2 * kPi * hz * t));
          },
          [](double) { return grip(); }};
}

std::vector<Segment> axes_segments() {
  return {still("still", 1.0),
          single_axis("x", 0, 0.12, 3.0),
          single_axis("y", 1, 0.08, 3.0),
          single_axis("z", 2, 0.25, 3.0),
          single_axis("rx", 3, 25 * kDeg, 3.0),
          single_axis("ry", 4, 25 * kDeg, 3.0),
          single_axis("rz", 5, 40 * kDeg, 3.0),
          still("still", 1.0)};
}

std::vector<Segment> combined_segments() {
  // Incommensurate frequencies, so every pair of axes moves together at some point.
  const Vector6d amplitude{0.08, 0.06, 0.15, 18 * kDeg, 18 * kDeg, 30 * kDeg};
  const Vector6d hz{0.11, 0.17, 0.07, 0.13, 0.19, 0.23};
  constexpr double kDuration = 20.0;
  return {{"combined", kDuration,
           [=](double t) {
             const double envelope = ramp(t / 1.0) * ramp((kDuration - t) / 1.0);
             Vector6d d;
             for (int i = 0; i < 6; ++i)
               d[i] = envelope * amplitude[i] * std::sin(2 * kPi * hz[i] * t);
             return d;
           },
           [](double) { return grip(); }}};
}

std::vector<Segment> shake_segments() {
  return {still("still", 1.0), shake("shake-x", 0, 0.04, 3.0, 3.0),
          shake("shake-y", 1, 0.03, 3.0, 3.0), shake("shake-rz", 5, 20 * kDeg, 2.5, 3.0),
          still("still", 1.0)};
}

std::vector<Segment> violent_shake_segments() {
  // Three strokes of a 2.5 Hz swing in 1.2 s, eased in and out over 0.2 s: the board swept
  // along one direction (mostly sideways, partly towards the camera) and turned, in phase,
  // about one axis (mostly its normal), so the peak speeds are 0.8 m/s and 4.7 rad/s and
  // the board stops at each turning point, where its blur is small.
  constexpr double kHz = 2.5, kDuration = 1.2, kEase = 0.2;
  constexpr double kSpeed = 0.8, kSpin = 4.7;  // [m/s], [rad/s]
  const double w = 2 * kPi * kHz;
  const Eigen::Vector3d along = Eigen::Vector3d(0.6, 0.35, 0.72).normalized();
  const Eigen::Vector3d about = Eigen::Vector3d(0.35, 0.5, 0.8).normalized();
  Vector6d amplitude;
  amplitude << kSpeed / w * along, kSpin / w * about;
  return {still("still", 1.0),
          {"violent-shake", kDuration,
           [=](double t) {
             // Smooth, so the speed has no step that the shutter would average unevenly.
             const double envelope = ramp(t / kEase) * ramp((kDuration - t) / kEase);
             return (amplitude * envelope * std::sin(w * t)).eval();
           },
           [](double) { return grip(); }},
          still("still", 1.0)};
}

std::vector<Segment> far_segments() {
  constexpr double kFar = 1.7;  // home 0.8 m + 1.7 m = 2.5 m
  return {still("still", 1.0),
          {"far-out", 5.0, [=](double t) { return axis(2, kFar * ramp(t / 5.0)); },
           [](double) { return grip(); }},
          {"far", 3.0,
           [=](double t) {
             Vector6d d = axis(2, kFar);
             d[0] = 0.15 * std::sin(2 * kPi * t / 3.0);
             d[5] = 20 * kDeg * std::sin(2 * kPi * t / 3.0);
             return d;
           },
           [](double) { return grip(); }},
          {"far-back", 5.0, [=](double t) { return axis(2, kFar * (1.0 - ramp(t / 5.0))); },
           [](double) { return grip(); }}};
}

std::vector<Segment> tilt_segments() {
  return {still("still", 1.0),
          single_axis("tilt-rx", 3, 60 * kDeg, 5.0),
          single_axis("tilt-ry", 4, 60 * kDeg, 5.0),
          {"tilt-both", 4.0,
           [](double t) {
             Vector6d d = Vector6d::Zero();
             d[3] = 45 * kDeg * bump(t / 4.0);
             d[4] = -45 * kDeg * bump(t / 4.0);
             return d;
           },
           [](double) { return grip(); }}};
}

std::vector<Segment> steep_segments() {
  // Tilts far beyond the tour's 60 degrees, slowly (at most about 45 degrees a second, so a
  // marker travels 1 to 2 px a frame and blurs less than that): each axis to 75 degrees
  // either way, then to 80, where a marker's ring is a few pixels across the tilt.
  return {still("still", 1.0),
          single_axis("steep-rx", 3, 75 * kDeg, 10.0),
          single_axis("steep-ry", 4, 75 * kDeg, 10.0),
          single_axis("steep-rx-80", 3, 80 * kDeg, 10.0),
          single_axis("steep-ry-80", 4, 80 * kDeg, 10.0),
          still("still", 1.0)};
}

std::vector<Segment> edge_segments() {
  // At 0.8 m the 60 degree view is +-0.46 m wide and +-0.35 m high: these offsets put the
  // outer markers beyond the image border.
  auto out = [](const std::string& phase, int i, double amplitude) {
    return Segment{phase, 3.0, [=](double t) { return axis(i, amplitude * bump(t / 3.0)); },
                   [](double) { return grip(); }};
  };
  return {still("still", 1.0), out("edge-left", 0, -0.45), out("edge-right", 0, 0.45),
          out("edge-top", 1, -0.36), out("edge-bottom", 1, 0.30)};
}

std::vector<Segment> occluded_segments() {
  auto cover = [](const std::string& phase, double marker_x) {
    return Segment{phase, 4.0,
                   [](double t) {
                     Vector6d d = Vector6d::Zero();
                     d[0] = 0.03 * std::sin(2 * kPi * t / 4.0);
                     d[5] = 8 * kDeg * std::sin(2 * kPi * t / 4.0);
                     return d;
                   },
                   [=](double t) {
                     const double s = bump(t / 4.0);
                     return HandState{marker_x * std::min(1.0, 1.6 * s), 0.025 + 0.04 * s};
                   }};
  };
  return {still("still", 1.0), cover("cover-D", -0.075), cover("cover-C", 0.075),
          still("still", 1.0)};
}

std::vector<Segment> still_segments() { return {still("still", 10.0)}; }

std::vector<Segment> ramp_segments() {
  // Per axis, out at a slow constant speed to beyond the largest threshold the product may
  // have (1.5 cm, 3 degrees at 0.8 m), held, eased back and at rest: where the command
  // starts is the threshold the operator feels.
  constexpr double kOut = 3.0, kHold = 0.5, kBack = 1.0;
  const char* names[] = {"ramp-x", "ramp-y", "ramp-z", "ramp-rx", "ramp-ry", "ramp-rz"};
  std::vector<Segment> all{still("still", 1.0)};
  for (int i = 0; i < 6; ++i) {
    const double amplitude = i < 3 ? 0.025 : 5 * kDeg;
    all.push_back({names[i], kOut + kHold + kBack,
                   [=](double t) {
                     const double out = std::min(1.0, t / kOut);
                     const double back = ramp((t - kOut - kHold) / kBack);
                     return axis(i, amplitude * (out - back));
                   },
                   [](double) { return grip(); }});
    all.push_back(still("still", 1.0));
  }
  return all;
}

/// The board moving gently about its home pose, as an operator holds it while the light
/// changes: every axis at once, slow sinusoids of incommensurate frequencies.
Vector6d gentle(double t) {
  const Vector6d amplitude{0.05, 0.03, 0.08, 10 * kDeg, 10 * kDeg, 15 * kDeg};
  const Vector6d hz{0.13, 0.19, 0.07, 0.11, 0.17, 0.23};
  const double envelope = ramp(t / 1.0);
  Vector6d d;
  for (int i = 0; i < 6; ++i) d[i] = envelope * amplitude[i] * std::sin(2 * kPi * hz[i] * t);
  return d;
}

// The `light` scenario's phases [s]: the main light's colour temperature drifts from
// 6500 K to 3000 K (daylight giving way to tungsten, the camera's white balance fixed), the
// auto-exposure steps one stop up and down, a desk lamp of another colour switches on, and
// the light drifts back with the lamp on.
constexpr double kLightSteady = 2.0, kLightWarm = 10.0, kLightSteps = 8.0, kLightLamp = 6.0,
                 kLightBack = 8.0;
constexpr double kCoolK = 6500.0, kTungstenK = 3000.0;

std::vector<Segment> light_segments() {
  std::vector<Segment> all;
  double start = 0;
  for (const auto& [phase, duration] : {std::pair<const char*, double>{"steady", kLightSteady},
                                        {"warm", kLightWarm},
                                        {"exposure", kLightSteps},
                                        {"lamp", kLightLamp},
                                        {"back", kLightBack}}) {
    all.push_back({phase, duration, [=](double t) { return gentle(start + t); },
                   [](double) { return grip(); }});
    start += duration;
  }
  return all;
}

/// The `light` scenario's change of the light at time t [s].
LightChange light_change(double t) {
  if ((t -= kLightSteady) < 0) return {};
  if (t < kLightWarm) return {kCoolK + (kTungstenK - kCoolK) * ramp(t / kLightWarm), 0.0, 0.0};
  if ((t -= kLightWarm) < kLightSteps) {
    // An auto-exposure's steps: one stop up, back, one stop down, back, 2 s each.
    return {kTungstenK, t < 2.0 ? 1.0 : t < 4.0 ? 0.0 : t < 6.0 ? -1.0 : 0.0, 0.0};
  }
  if ((t -= kLightSteps) < kLightLamp) {
    // The lamp switches on after 1 s; the auto-exposure answers a second later.
    return {kTungstenK, t < 2.0 ? 0.0 : -1.0, t < 1.0 ? 0.0 : 1.0};
  }
  t -= kLightLamp;
  return {kTungstenK + (kCoolK - kTungstenK) * ramp(t / kLightBack), -1.0, 1.0};
}

std::vector<Segment> segments_of(const std::string& name) {
  if (name == "axes") return axes_segments();
  if (name == "combined") return combined_segments();
  if (name == "shake") return shake_segments();
  if (name == "far") return far_segments();
  if (name == "tilt") return tilt_segments();
  if (name == "edge") return edge_segments();
  if (name == "occluded") return occluded_segments();
  if (name == "still") return still_segments();
  if (name == "ramp") return ramp_segments();
  if (name == "violent-shake") return violent_shake_segments();
  if (name == "light") return light_segments();
  if (name == "steep") return steep_segments();
  if (name == "tour") {
    std::vector<Segment> all;
    for (const char* part : {"axes", "combined", "shake", "far", "tilt", "edge", "occluded"}) {
      for (Segment& s : segments_of(part)) all.push_back(std::move(s));
    }
    return all;
  }
  std::string known;
  for (const ScenarioInfo& info : scenario_catalogue()) {
    known += (known.empty() ? "" : ", ") + info.name;
  }
  throw Error(fmt::format("\"{}\": unknown scenario; known are {}", name, known));
}

double total_duration(const std::vector<Segment>& segments) {
  double d = 0;
  for (const Segment& s : segments) d += s.duration;
  return d;
}

}  // namespace

const std::vector<ScenarioInfo>& scenario_catalogue() {
  static const std::vector<ScenarioInfo> catalogue = [] {
    std::vector<ScenarioInfo> c = {
        {"axes", "each of the six axes out and back in turn: x, y, z, rx, ry, rz", 0},
        {"combined", "all six axes at once, sinusoids of incommensurate frequencies", 0},
        {"shake", "fast shakes along x, y and about z (3 Hz), with motion blur", 0},
        {"far", "away from the camera to 2.5 m and back, moving at the far end", 0},
        {"tilt", "strong tilts to 60 degrees about x, about y, and both", 0},
        {"edge", "partly outside the frame at each border in turn", 0},
        {"occluded", "the hand's fingers slide over marker D, then over marker C", 0},
        {"still", "the board held still: only the hand's tremor and sway", 0},
        {"ramp", "each axis in turn slowly out to 2.5 cm or 5 degrees, held, back, at rest", 0},
        {"tour", "all of the above in sequence except still and ramp", 0},
        {"violent-shake",
         "a 1.2 s violent shake (2.5 Hz, up to 0.8 m/s and 4.7 rad/s) between two rests", 0},
        {"light",
         "the light changes while the board moves gently: 6500 K to 3000 K, "
         "exposure steps of one stop, a lamp switched on",
         0},
        {"steep", "slow extreme tilts: to 75 degrees about x, about y, then to 80 degrees", 0},
    };
    for (ScenarioInfo& info : c) info.duration_s = total_duration(segments_of(info.name));
    return c;
  }();
  return catalogue;
}

Scenario::Scenario(const std::string& name, std::uint64_t seed)
    : name_(name), segments_(segments_of(name)), duration_(total_duration(segments_)) {
  if (name == "light") light_ = light_change;
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 0x51ED);
  std::uniform_real_distribution<double> phase(0.0, 2 * kPi);
  std::uniform_real_distribution<double> jitter(0.8, 1.2);
  for (int i = 0; i < 6; ++i) {
    const bool linear = i < 3;
    // Physiological tremor (8-12 Hz, fractions of a millimetre) and slow postural sway.
    const double sway = linear ? 0.0015 : 0.25 * kDeg;
    const double tremor = linear ? 0.0002 : 0.03 * kDeg;
    tremor_[i][0] = {sway * jitter(rng), 2 * kPi * 0.25 * jitter(rng), phase(rng)};
    tremor_[i][1] = {0.5 * sway * jitter(rng), 2 * kPi * 0.7 * jitter(rng), phase(rng)};
    tremor_[i][2] = {tremor * jitter(rng), 2 * kPi * 10.0 * jitter(rng), phase(rng)};
  }
}

Eigen::Isometry3d Scenario::home_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.0, 0.8);
  return T;
}

SceneState Scenario::at(double t) const {
  t = std::clamp(t, 0.0, duration_);
  // The segment holding t; the end itself is the last segment's end.
  const Segment* segment = &segments_.back();
  double start = duration_ - segment->duration;
  double begin = 0;
  for (const Segment& s : segments_) {
    if (t < begin + s.duration) {
      segment = &s;
      start = begin;
      break;
    }
    begin += s.duration;
  }
  const double local = std::min(t - start, segment->duration);
  Vector6d d = segment->displacement(local);
  for (int i = 0; i < 6; ++i) {
    for (const Eigen::Vector3d& c : tremor_[i]) d[i] += c[0] * std::sin(c[1] * t + c[2]);
  }
  SceneState state;
  state.T_camera_board = apply_displacement(home_pose(), d);
  state.hand = segment->hand(local);
  if (light_) state.light = light_(t);
  state.phase = segment->phase;
  return state;
}

}  // namespace markerservo
