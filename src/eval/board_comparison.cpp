#include "markerservo/eval/board_comparison.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <opencv2/core/utility.hpp>

#include "markerservo/core/error.hpp"
#include "markerservo/core/tag_codes.hpp"
#include "markerservo/detector.hpp"
#include "markerservo/eval/plot.hpp"
#include "markerservo/synth/synth_source.hpp"

namespace markerservo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The colour of each kind in the plots, by its place in BoardKind.
PlotColour kind_colour(BoardKind kind) {
  switch (kind) {
    case BoardKind::colour:
      return {0.85, 0.33, 0.10};
    case BoardKind::aruco:
      return {0.00, 0.45, 0.70};
    case BoardKind::apriltag:
      return {0.00, 0.62, 0.45};
  }
  return {0.5, 0.5, 0.5};
}

/// Per axis, the gain times the axis's sensitivity [1/s], as the twist check takes it.
Vector6d gains_of(const ServoSettings& s) {
  Vector6d g;
  for (int i = 0; i < 6; ++i) {
    g[i] = (i < 3 ? s.gain_linear : s.gain_angular) * s.sensitivity[static_cast<std::size_t>(i)];
  }
  return g;
}

/// Largest finite |v[i]| over axes [from, to); NaN when none is finite.
double worst_of(const Vector6d& v, int from, int to) {
  double worst = kNaN;
  for (int i = from; i < to; ++i) {
    if (std::isfinite(v[i]) && !(std::abs(v[i]) <= worst)) worst = std::abs(v[i]);
  }
  return worst;
}

/// Smallest own coefficient over the measurable axes; NaN when none is.
double worst_own(const TwistRegression& r) {
  double own = kNaN;
  for (int i = 0; i < 6; ++i) {
    if (r.measurable[static_cast<std::size_t>(i)] && !(r.beta(i, i) >= own)) own = r.beta(i, i);
  }
  return own;
}

/// Largest cross coefficient over the measurable axes; NaN when none is.
double worst_cross(const TwistRegression& r) { return r.any_measurable() ? r.max_leak() : kNaN; }

/// Smallest R-squared over the measurable axes; NaN when none is.
double worst_r_squared(const TwistRegression& r) {
  double r2 = kNaN;
  for (int i = 0; i < 6; ++i) {
    if (r.measurable[static_cast<std::size_t>(i)] && !(r.r_squared[i] >= r2)) r2 = r.r_squared[i];
  }
  return r2;
}

/// "0.123", or "-" for NaN.
std::string number(double v, const char* format = "{:.3f}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : std::string("-");
}

/// Six values as a JSON array; NaN becomes null.
nlohmann::json six(const Vector6d& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    a.push_back(std::isfinite(v[i]) ? nlohmann::json(v[i]) : nlohmann::json(nullptr));
  }
  return a;
}

nlohmann::json finite_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

/// The twist figures over the frames of `phase` in `e` (the configured law's evaluation).
PhaseTwist phase_twist(const TwistEval& e, const std::vector<bool>& still,
                       const std::string& phase) {
  PhaseTwist p;
  p.phase = phase;
  std::vector<Vector6d> twist, truth, commanded, true_valid;
  std::vector<double> time;
  for (std::size_t k = 0; k < e.phase.size(); ++k) {
    if (e.phase[k] != phase) continue;
    ++p.frames;
    twist.push_back(e.twist[k]);
    truth.push_back(e.truth[k]);
    time.push_back(e.time[k]);
    if (e.twist[k].allFinite()) {
      commanded.push_back(e.twist[k]);
      true_valid.push_back(e.truth[k]);
    }
    if (!still[k]) continue;
    ++p.creep.still;
    if (!e.twist[k].allFinite()) continue;  // an invalid frame commands nothing
    p.creep.largest = p.creep.largest.cwiseMax(e.twist[k].cwiseAbs());
    if ((e.twist[k].array() != 0).any()) ++p.creep.commanding;
  }
  Vector6d zone;
  zone << Eigen::Vector3d::Constant(e.servo.dead_zone_linear),
      Eigen::Vector3d::Constant(e.servo.dead_zone_angular);
  p.feel = measure_feel(twist, truth, time, gains_of(e.servo), zone);
  p.regression = regress_twist(commanded, true_valid);
  return p;
}

/// Median of the times of the frames of `phase` (every frame for an empty phase) [ms].
double phase_median(const std::vector<double>& ms, const std::vector<std::string>& phases,
                    const std::string& phase) {
  std::vector<double> v;
  for (std::size_t k = 0; k < ms.size() && k < phases.size(); ++k) {
    if (phase.empty() || phases[k] == phase) v.push_back(ms[k]);
  }
  return median_of(std::move(v));
}

nlohmann::json row_to_json(const ComparisonRow& r) {
  nlohmann::json j;
  j["frames"] = r.counts.frames;
  j["detection_rate"] = r.counts.detection_rate();
  j["error_free_rate"] = r.counts.error_free_rate();
  j["one_missed"] = r.counts.one_missed;
  j["two_or_more_missed"] = r.counts.two_or_more_missed;
  j["wrong_frames"] = r.counts.wrong;
  // No found marker, no error figures: null, not 0.
  const auto px = [&](double v) {
    return r.error.count > 0 ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  j["centre_error_px"] = {{"count", r.error.count},
                          {"rms", px(r.error.rms)},
                          {"median", px(r.error.median)},
                          {"p95", px(r.error.p95)},
                          {"max", px(r.error.max)}};
  j["creep"] = {{"still_frames", r.creep.still},
                {"commanding", r.creep.commanding},
                {"share", r.creep.share()},
                {"largest", six(r.creep.largest)}};
  j["feel"] = {{"jitter", six(r.feel.jitter)},
               {"jitter_frames", r.feel.jitter_frames},
               {"lag_frames", six(r.feel.lag_frames)},
               {"lag_ms", six(r.feel.lag_ms())},
               {"worst_jitter_linear", finite_or_null(worst_of(r.feel.jitter, 0, 3))},
               {"worst_jitter_angular", finite_or_null(worst_of(r.feel.jitter, 3, 6))},
               {"worst_lag_frames", finite_or_null(worst_of(r.feel.lag_frames, 0, 6))}};
  std::vector<double> own(6, kNaN);
  std::vector<bool> measurable(6, false);
  for (int i = 0; i < 6; ++i) {
    measurable[static_cast<std::size_t>(i)] = r.regression.measurable[static_cast<std::size_t>(i)];
    if (measurable[static_cast<std::size_t>(i)])
      own[static_cast<std::size_t>(i)] = r.regression.beta(i, i);
  }
  nlohmann::json own_json = nlohmann::json::array();
  for (const double v : own) own_json.push_back(finite_or_null(v));
  j["twist"] = {{"frames", r.twist_frames},
                {"samples", r.regression.samples},
                {"measurable", measurable},
                {"own", own_json},
                {"r_squared", six(r.regression.r_squared)},
                {"worst_own", finite_or_null(worst_own(r.regression))},
                {"worst_cross", finite_or_null(worst_cross(r.regression))},
                {"worst_r_squared", finite_or_null(worst_r_squared(r.regression))},
                {"summary", twist_summary(r.regression)}};
  j["detect_ms"] = {{"tracking_median", finite_or_null(r.tracking_ms)},
                    {"full_frame_median", finite_or_null(r.full_frame_ms)}};
  return j;
}

/// A file name's form of a phase: letters, digits and '-' kept, the rest '_'.
std::string file_part(const std::string& phase) {
  std::string s = phase;
  for (char& ch : s) {
    const bool keep = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                      (ch >= '0' && ch <= '9') || ch == '-';
    if (!keep) ch = '_';
  }
  return s.empty() ? "all" : s;
}

}  // namespace

std::string comparable_kind_names() {
  std::vector<std::string_view> built;
  for (const ComparableKind& c : kComparableKinds) {
    if (c.built) built.push_back(enum_name(c.kind));
  }
  return fmt::format("{}", fmt::join(built, ", "));
}

std::vector<BoardKind> parse_board_kinds(const std::string& list) {
  std::vector<BoardKind> kinds;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = list.find(',', begin);
    const std::string name =
        list.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    if (name.empty()) {
      throw Error(fmt::format("{}: an empty board kind; name kinds separated by commas, of {}",
                              list, enum_names_text<BoardKind>()));
    }
    const std::optional<BoardKind> kind = parse_enum<BoardKind>(name);
    if (!kind) {
      throw Error(fmt::format("{}: \"{}\" is not a board kind; must be one of {}", list, name,
                              enum_names_text<BoardKind>()));
    }
    const auto entry = std::find_if(kComparableKinds.begin(), kComparableKinds.end(),
                                    [&](const ComparableKind& c) { return c.kind == *kind; });
    if (entry == kComparableKinds.end() || !entry->built) {
      throw Error(
          fmt::format("{}: board kind \"{}\" cannot be compared yet: this build does "
                      "not render and detect it; the kinds it compares are {}",
                      list, name, comparable_kind_names()));
    }
    if (std::find(kinds.begin(), kinds.end(), *kind) != kinds.end()) {
      throw Error(fmt::format("{}: board kind \"{}\" is named twice", list, name));
    }
    kinds.push_back(*kind);
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return kinds;
}

BoardModel board_of_kind(const BoardModel& configured, BoardKind kind) {
  if (configured.kind == kind) return configured;
  BoardModel b;  // the defaults of a board of no kind in particular
  b.name = fmt::format("{} ({})", configured.name, enum_name(kind));
  b.kind = kind;
  b.width = configured.width;
  b.height = configured.height;
  b.plate = configured.plate;
  b.outer_size = configured.outer_size;
  b.filter_size = 0;
  switch (kind) {
    case BoardKind::colour: {
      const BoardModel& d = default_config().board;
      b.colours = d.colours;
      b.inner_size = configured.outer_size * d.inner_size / d.outer_size;
      for (std::size_t i = 0; i < 4; ++i) {
        b.markers[i] = d.markers[i];
        b.markers[i].position = configured.markers[i].position;
        b.markers[i].id = -1;
      }
      break;
    }
    case BoardKind::aruco:
    case BoardKind::apriltag: {
      b.dictionary = BoardModel{}.dictionary;  // aruco: 4x4_50
      b.family = BoardModel{}.family;          // apriltag: tag36h11
      // The code inside the black border, as the configuration derives it.
      b.inner_size = b.outer_size * tag_code_cells(b) / tag_cells_across(b);
      for (std::size_t i = 0; i < 4; ++i) {
        MarkerSpec& m = b.markers[i];
        m.name = kMarkerNames[i];
        m.position = configured.markers[i].position;
        m.id = static_cast<int>(i);
      }
      break;
    }
  }
  return b;
}

double median_of(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const std::size_t n = values.size();
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n / 2),
                   values.end());
  const double upper = values[n / 2];
  if (n % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(),
                                          values.begin() + static_cast<std::ptrdiff_t>(n / 2)));
}

std::vector<KindComparison> compare_board_kinds(const Config& config,
                                                const std::vector<BoardKind>& kinds,
                                                const ComparisonOptions& options,
                                                const ComparisonProgress& progress) {
  if (options.input.rfind("synth:", 0) != 0) {
    throw Error(
        fmt::format("{}: the comparison renders each board kind anew and needs "
                    "synth:SCENARIO[:LIGHTING[:SEED]]",
                    options.input));
  }
  std::vector<KindComparison> out;
  for (std::size_t n = 0; n < kinds.size(); ++n) {
    KindComparison k;
    k.kind = kinds[n];
    k.board = board_of_kind(config.board, k.kind);
    Config c = config;
    c.board = k.board;
    const std::unique_ptr<FrameSource> source = open_input(options.input, c);
    k.source = source->description();
    DetectorOptions tracking;
    tracking.kind = options.detector;
    tracking.classifier = c.detector;
    DetectorOptions full = tracking;
    full.tracking = false;
    const std::unique_ptr<Detector> tracker = make_detector(c.board, c.camera, tracking);
    const std::unique_ptr<Detector> searcher = make_detector(c.board, c.camera, full);
    std::optional<int> total = source->frame_count();
    if (options.max_frames > 0)
      total = std::min(total.value_or(options.max_frames), options.max_frames);
    std::vector<Detection> detections;
    std::vector<FrameTruth> truth;
    for (int i = 0; options.max_frames <= 0 || i < options.max_frames; ++i) {
      std::optional<cv::Mat> frame = source->next();
      if (!frame) break;
      std::optional<FrameTruth> t = source->truth();
      if (!t) throw Error(fmt::format("{}: the footage brings no truth", options.input));
      // Alternate which goes first, so neither always finds the frame in the cache.
      const auto timed = [&](Detector& d, std::vector<double>& ms) {
        const auto start = std::chrono::steady_clock::now();
        Detection det = d.detect(*frame);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
        return det;
      };
      // Both detectors on one thread, as `bench` times them; the renderer keeps its threads.
      const int threads = cv::getNumThreads();
      cv::setNumThreads(1);
      if (i % 2 == 0) {
        detections.push_back(timed(*tracker, k.times.tracking_ms));
        static_cast<void>(timed(*searcher, k.times.full_frame_ms));
      } else {
        static_cast<void>(timed(*searcher, k.times.full_frame_ms));
        detections.push_back(timed(*tracker, k.times.tracking_ms));
      }
      cv::setNumThreads(threads);
      k.phase_of_frame.push_back(t->phase);
      truth.push_back(std::move(*t));
      if (progress) progress(n, i, total);
    }
    k.detection = evaluate_detections(detections, truth, options.eval);
    k.twist = evaluate_twist(detections, truth, c, c.servo,
                             fmt::format("{} (configured)", enum_name(c.servo.law)));
    const std::vector<bool> still = still_frames(k.twist.truth);
    for (const PhaseSummary& p : k.detection.phases) {
      k.phases.push_back(phase_twist(k.twist, still, p.phase));
    }
    out.push_back(std::move(k));
  }
  return out;
}

std::vector<ComparisonRow> comparison_rows(const KindComparison& k) {
  std::vector<ComparisonRow> rows;
  ComparisonRow all;
  all.counts = k.detection.counts;
  all.error = k.detection.error;
  all.twist_frames = k.twist.frames;
  all.creep = k.twist.creep;
  all.feel = k.twist.feel;
  all.regression = k.twist.regression;
  all.tracking_ms = median_of(k.times.tracking_ms);
  all.full_frame_ms = median_of(k.times.full_frame_ms);
  rows.push_back(all);
  for (std::size_t i = 0; i < k.detection.phases.size(); ++i) {
    const PhaseSummary& p = k.detection.phases[i];
    ComparisonRow r;
    r.phase = p.phase;
    r.counts = p.counts;
    r.error = p.error;
    if (i < k.phases.size()) {
      r.twist_frames = k.phases[i].frames;
      r.creep = k.phases[i].creep;
      r.feel = k.phases[i].feel;
      r.regression = k.phases[i].regression;
    }
    r.tracking_ms = phase_median(k.times.tracking_ms, k.phase_of_frame, p.phase);
    r.full_frame_ms = phase_median(k.times.full_frame_ms, k.phase_of_frame, p.phase);
    rows.push_back(r);
  }
  return rows;
}

std::string comparison_table(const std::vector<KindComparison>& kinds) {
  std::string md =
      "| phase | board | frames | within 1.5 px | wrong | centre RMS / p95 [px] | creep | "
      "jitter [mm/s, deg/s] | worst lag [frames] | twist own / cross / R² | full frame / "
      "tracking [ms] |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|\n";
  std::vector<std::vector<ComparisonRow>> rows;
  for (const KindComparison& k : kinds) rows.push_back(comparison_rows(k));
  const std::size_t n = rows.empty() ? 0 : rows.front().size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < kinds.size(); ++j) {
      if (i >= rows[j].size()) continue;
      const ComparisonRow& r = rows[j][i];
      const std::string creep =
          r.creep.still > 0 ? fmt::format("{:.1f} % of {}", 100 * r.creep.share(), r.creep.still)
                            : std::string("-");
      const double lag = worst_of(r.feel.lag_frames, 0, 6);
      const std::string twist =
          r.regression.any_measurable()
              ? fmt::format("{:.3f} / {:.3f} / {:.3f}", worst_own(r.regression),
                            worst_cross(r.regression), worst_r_squared(r.regression))
              : std::string("-");
      md += fmt::format(
          "| {} | {} | {} | {:.1f} % | {} | {} / {} | {} | {} / {} | {} | {} | {} / {} |\n",
          r.phase.empty() ? "all" : r.phase, enum_name(kinds[j].kind), r.counts.frames,
          100 * r.counts.detection_rate(), r.counts.wrong,
          number(r.error.count > 0 ? r.error.rms : kNaN),
          number(r.error.count > 0 ? r.error.p95 : kNaN), creep,
          number(1000 * worst_of(r.feel.jitter, 0, 3), "{:.2f}"),
          number(worst_of(r.feel.jitter, 3, 6) * 180 / std::numbers::pi, "{:.2f}"),
          number(lag, "{:.2f}"), twist, number(r.full_frame_ms), number(r.tracking_ms));
    }
  }
  return md;
}

nlohmann::json comparison_to_json(const std::vector<KindComparison>& kinds) {
  nlohmann::json out;
  out["axes"] = {"x", "y", "z", "rx", "ry", "rz"};
  out["units"] = {{"jitter", "m/s, rad/s"},
                  {"lag_frames", "frames"},
                  {"detect_ms", "ms"},
                  {"centre_error_px", "px"}};
  nlohmann::json list = nlohmann::json::array();
  for (const KindComparison& k : kinds) {
    nlohmann::json j;
    j["kind"] = enum_name(k.kind);
    j["board"] = k.board.name;
    j["source"] = k.source;
    if (k.kind == BoardKind::aruco) j["dictionary"] = enum_name(k.board.dictionary);
    if (k.kind == BoardKind::apriltag) j["family"] = enum_name(k.board.family);
    j["law"] = k.twist.label;
    j["arm_frame"] = k.twist.arm_frame;
    const std::vector<ComparisonRow> rows = comparison_rows(k);
    j["all"] = row_to_json(rows.front());
    nlohmann::json phases = nlohmann::json::array();
    for (std::size_t i = 1; i < rows.size(); ++i) {
      nlohmann::json p = row_to_json(rows[i]);
      p["phase"] = rows[i].phase;
      phases.push_back(p);
    }
    j["phases"] = phases;
    list.push_back(j);
  }
  out["kinds"] = list;
  return out;
}

std::vector<std::filesystem::path> write_comparison_report(const std::vector<KindComparison>& kinds,
                                                           const std::filesystem::path& dir,
                                                           const std::string& title) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw Failure(fmt::format("{}: cannot create this folder ({})", dir.string(), ec.message()));
  std::vector<std::filesystem::path> written{dir / "report.md"};
  std::ofstream md(written.front());
  md << "# " << title << "\n\n";
  for (const KindComparison& k : kinds) {
    md << "- " << enum_name(k.kind) << ": board `" << k.board.name << "`, " << k.source << "\n";
  }
  md << "\nPer phase and board: frames where every visible marker is found within 1.5 px, "
        "frames with a wrong detection, the centre error, the configured law's creep on still "
        "frames, its worst jitter (translations, rotations) and lag, the twist check's worst "
        "own coefficient, cross coefficient and R², and the median detection time per frame "
        "of the full-frame and the tracking detector on the same frames.\n\n"
     << comparison_table(kinds) << "\n";

  std::vector<std::vector<ComparisonRow>> rows;
  std::vector<std::string> names;
  std::vector<PlotColour> colours;
  for (const KindComparison& k : kinds) {
    rows.push_back(comparison_rows(k));
    names.emplace_back(enum_name(k.kind));
    colours.push_back(kind_colour(k.kind));
  }
  const std::size_t n = rows.empty() ? 0 : rows.front().size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::string phase = rows.front()[i].phase.empty() ? "all frames" : rows.front()[i].phase;
    BarChart chart;
    chart.title = fmt::format("{}: the board kinds side by side", phase);
    chart.series = names;
    chart.colours = colours;
    BarPanel rate{
        "share of frames [%]", 105, {"within 1.5 px", "without error"}, {{}, {}}, "{:.1f}"};
    BarPanel error{"centre error [px]", 0, {"RMS", "p95"}, {{}, {}}, "{:.2f}"};
    BarPanel time{
        "detection time per frame [ms]", 0, {"full frame", "tracking"}, {{}, {}}, "{:.2f}"};
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const ComparisonRow& r = i < rows[j].size() ? rows[j][i] : ComparisonRow{};
      rate.values[0].push_back(100 * r.counts.detection_rate());
      rate.values[1].push_back(100 * r.counts.error_free_rate());
      const bool measured = r.error.count > 0;
      error.values[0].push_back(measured ? r.error.rms : kNaN);
      error.values[1].push_back(measured ? r.error.p95 : kNaN);
      time.values[0].push_back(r.full_frame_ms);
      time.values[1].push_back(r.tracking_ms);
    }
    const auto top = [](const BarPanel& p, double least) {
      double m = least;
      for (const auto& g : p.values) {
        for (const double v : g) {
          if (std::isfinite(v)) m = std::max(m, v);
        }
      }
      return 1.15 * m;
    };
    error.y_max = top(error, 0.1);
    time.y_max = top(time, 0.1);
    chart.panels = {rate, error, time};
    const std::filesystem::path png =
        dir / fmt::format("compare_{:02d}_{}.png", i, file_part(rows.front()[i].phase));
    write_bar_chart(chart, png);
    md << "![" << phase << "](" << png.filename().string() << ")\n\n";
    written.push_back(png);
  }
  md.flush();
  if (!md) throw Failure(fmt::format("{}: cannot write this file", written.front().string()));
  return written;
}

}  // namespace markerservo
