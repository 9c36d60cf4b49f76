#include "markerservo/eval/detection_eval.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>

#include "markerservo/core/board.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Linear interpolation between the closest ranks of a sorted sample, q in [0, 1].
double quantile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t j = std::min(i + 1, sorted.size() - 1);
  return sorted[i] + (pos - static_cast<double>(i)) * (sorted[j] - sorted[i]);
}

ErrorStats stats_of(std::vector<double> errors) {
  ErrorStats s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  std::sort(errors.begin(), errors.end());
  const double sum_sq = std::accumulate(errors.begin(), errors.end(), 0.0,
                                        [](double acc, double e) { return acc + e * e; });
  s.rms = std::sqrt(sum_sq / static_cast<double>(errors.size()));
  s.median = quantile(errors, 0.5);
  s.p95 = quantile(errors, 0.95);
  s.max = errors.back();
  return s;
}

void count_frame(FrameCounts& c, const FrameEval& f) {
  ++c.frames;
  c.one_missed += f.missed == 1 ? 1 : 0;
  c.two_or_more_missed += f.missed >= 2 ? 1 : 0;
  c.wrong += f.wrong ? 1 : 0;
  c.with_error += f.missed > 0 || f.wrong ? 1 : 0;
  c.detected += f.detected ? 1 : 0;
}

void check_options(const EvalOptions& o) {
  if (!(o.accurate_px > 0 && o.accurate_px < 1000)) {
    throw Error(fmt::format("accurate_px = {}: must be in (0, 1000) px", o.accurate_px));
  }
  if (!(o.wrong_px >= o.accurate_px && o.wrong_px < 1e4)) {
    throw Error(fmt::format("wrong_px = {}: must be in [accurate_px = {}, 10000) px", o.wrong_px,
                            o.accurate_px));
  }
  if (!(o.visible_fraction > 0 && o.visible_fraction <= 1)) {
    throw Error(fmt::format("visible_fraction = {}: must be in (0, 1]", o.visible_fraction));
  }
}

MarkerFrameEval evaluate_marker(const FrameTruth& truth, const MarkerObservation& obs,
                                std::size_t k, const EvalOptions& o) {
  const MarkerTruth& t = truth.markers[k];
  MarkerFrameEval m;
  m.status = obs.status;
  m.visible = t.visibility >= o.visible_fraction;
  m.error_px = kNaN;
  if (obs.status != MarkerStatus::found) {
    m.outcome = m.visible ? MarkerOutcome::missed : MarkerOutcome::hidden;
    return m;
  }
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < 4; ++j) {
    if (j != k) nearest = std::min(nearest, (truth.markers[j].uv - t.uv).norm());
  }
  const double wrong_px = std::min(o.wrong_px, 0.5 * nearest);
  m.error_px = (obs.uv - t.uv).norm();
  // Negated comparisons, so that a NaN centre counts as wrong.
  if (t.visibility <= 0 || !(m.error_px <= wrong_px)) {
    m.outcome = MarkerOutcome::wrong;
  } else {
    m.outcome = m.error_px <= o.accurate_px ? MarkerOutcome::accurate : MarkerOutcome::inaccurate;
  }
  return m;
}

std::string percent(int n, int of) {
  return of > 0 ? fmt::format("{:.1f} %", 100.0 * n / of) : std::string("-");
}

std::string count_and_percent(int n, int of) { return fmt::format("{} ({})", n, percent(n, of)); }

std::string px(double v, int count) {
  return count > 0 ? fmt::format("{:.3f}", v) : std::string("-");
}

/// Consecutive runs of one phase along the timeline, as plot sections.
std::vector<PlotSection> phase_sections(const DetectionReport& r) {
  std::vector<PlotSection> sections;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const auto x = static_cast<double>(i);
    if (sections.empty() || sections.back().label != r.frames[i].phase) {
      sections.push_back({x, x + 1, r.frames[i].phase});
    } else {
      sections.back().x_end = x + 1;
    }
  }
  return sections;
}

// Marker colours of the default board (red, green, yellow, magenta), darkened to read on white.
constexpr std::array<PlotColour, 4> kMarkerColours{
    {{0.85, 0.10, 0.10}, {0.10, 0.60, 0.15}, {0.85, 0.62, 0.00}, {0.75, 0.10, 0.75}}};

void write_timeline(const DetectionReport& r, const fs::path& png) {
  LinePlot p;
  p.title = "Centre error per marker and frame";
  p.x_label = "frame";
  p.y_label = "centre error [px], log scale, clipped to 0.01 .. 100";
  p.x_min = 0;
  p.x_max = std::max(1.0, static_cast<double>(r.frames.size()));
  p.y_min = 0.01;
  p.y_max = 100;
  p.y_log = true;
  p.y_reference = {r.options.accurate_px};
  p.width = kReportPlotWidth;
  p.height = kTimelinePlotHeight;
  p.sections = phase_sections(r);
  for (std::size_t k = 0; k < 4; ++k) {
    LineSeries s;
    s.label = std::string(1, kMarkerNames[k]);
    s.colour = kMarkerColours[k];
    s.width = 1.0;
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      s.x.push_back(static_cast<double>(i) + 0.5);
      s.y.push_back(r.frames[i].markers[k].error_px);
    }
    p.series.push_back(std::move(s));
  }
  EventRow one{"1 missed", {0.95, 0.55, 0.10}, {}};
  EventRow two{"2+ missed", {0.85, 0.05, 0.05}, {}};
  EventRow wrong{"wrong", {0.05, 0.05, 0.05}, {}};
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    const FrameEval& f = r.frames[i];
    const double x = static_cast<double>(i) + 0.5;
    if (f.missed == 1) one.x.push_back(x);
    if (f.missed >= 2) two.x.push_back(x);
    if (f.wrong) wrong.x.push_back(x);
  }
  p.events = {one, two, wrong};
  write_line_plot(p, png);
}

void write_strip(const DetectionReport& r, const fs::path& png) {
  StripChart s;
  s.title = "Outcome per marker and frame";
  s.x_label = "frame";
  s.width = kReportPlotWidth;
  s.height = kStripPlotHeight;
  s.legend = {{"not in view", {0.90, 0.90, 0.90}},
              {"not in view, predicted", {0.97, 0.93, 0.70}},
              {fmt::format("found, <= {:g} px", r.options.accurate_px), {0.20, 0.70, 0.25}},
              {fmt::format("found, > {:g} px", r.options.accurate_px), {0.55, 0.80, 0.95}},
              {"missed", {0.90, 0.10, 0.10}},
              {"missed, predicted", {0.95, 0.70, 0.05}},
              {"wrong", {0.05, 0.05, 0.05}}};
  s.sections = phase_sections(r);
  for (std::size_t k = 0; k < 4; ++k) {
    s.row_labels.emplace_back(1, kMarkerNames[k]);
    std::vector<std::uint8_t> row;
    row.reserve(r.frames.size());
    for (const FrameEval& f : r.frames) {
      const MarkerFrameEval& m = f.markers[k];
      const bool predicted = m.status == MarkerStatus::predicted;
      switch (m.outcome) {
        case MarkerOutcome::hidden:
          row.push_back(predicted ? 1 : 0);
          break;
        case MarkerOutcome::accurate:
          row.push_back(2);
          break;
        case MarkerOutcome::inaccurate:
          row.push_back(3);
          break;
        case MarkerOutcome::missed:
          row.push_back(predicted ? 5 : 4);
          break;
        case MarkerOutcome::wrong:
          row.push_back(6);
          break;
      }
    }
    s.rows.push_back(std::move(row));
  }
  write_strip_chart(s, png);
}

nlohmann::json stats_json(const ErrorStats& s) {
  return {{"count", s.count}, {"rms", s.rms}, {"median", s.median}, {"p95", s.p95}, {"max", s.max}};
}

nlohmann::json counts_json(const FrameCounts& c) {
  return {{"frames", c.frames},
          {"one_missed", c.one_missed},
          {"two_or_more_missed", c.two_or_more_missed},
          {"wrong", c.wrong},
          {"with_error", c.with_error},
          {"detected", c.detected},
          {"detection_rate", c.detection_rate()},
          {"error_free_rate", c.error_free_rate()}};
}

}  // namespace

double FrameCounts::detection_rate() const {
  return frames > 0 ? static_cast<double>(detected) / frames : 1.0;
}

double FrameCounts::error_free_rate() const {
  return frames > 0 ? static_cast<double>(frames - with_error) / frames : 1.0;
}

DetectionReport evaluate_detections(const std::vector<Detection>& detections,
                                    const std::vector<FrameTruth>& truth,
                                    const EvalOptions& options) {
  if (detections.size() != truth.size()) {
    throw Error(
        fmt::format("detections have {} frames, the truth {}: they must be the same "
                    "frames, one detection per truth row",
                    detections.size(), truth.size()));
  }
  check_options(options);
  DetectionReport r;
  r.options = options;
  r.frames.reserve(truth.size());
  std::vector<double> all;
  std::array<std::vector<double>, 4> per_marker;
  std::vector<std::vector<double>> per_phase;
  std::map<std::string, std::size_t> phase_index;

  for (std::size_t i = 0; i < truth.size(); ++i) {
    const FrameTruth& t = truth[i];
    FrameEval f;
    f.frame = t.frame;
    f.phase = t.phase;
    const auto [it, inserted] = phase_index.try_emplace(t.phase, r.phases.size());
    if (inserted) {
      r.phases.push_back({t.phase, {}, {}});
      per_phase.emplace_back();
    }
    const std::size_t phase = it->second;
    f.detected = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const MarkerFrameEval m = evaluate_marker(t, detections[i].markers[k], k, options);
      f.markers[k] = m;
      MarkerSummary& s = r.markers[k];
      s.visible += m.visible ? 1 : 0;
      s.found += m.status == MarkerStatus::found ? 1 : 0;
      s.predicted += m.status == MarkerStatus::predicted ? 1 : 0;
      s.accurate += m.outcome == MarkerOutcome::accurate ? 1 : 0;
      s.inaccurate += m.outcome == MarkerOutcome::inaccurate ? 1 : 0;
      s.missed += m.outcome == MarkerOutcome::missed ? 1 : 0;
      s.wrong += m.outcome == MarkerOutcome::wrong ? 1 : 0;
      f.visible += m.visible ? 1 : 0;
      f.missed += m.outcome == MarkerOutcome::missed ? 1 : 0;
      f.wrong = f.wrong || m.outcome == MarkerOutcome::wrong;
      if (m.visible && m.outcome != MarkerOutcome::accurate) f.detected = false;
      if (m.visible && m.status == MarkerStatus::found && m.outcome != MarkerOutcome::wrong) {
        all.push_back(m.error_px);
        per_marker[k].push_back(m.error_px);
        per_phase[phase].push_back(m.error_px);
      }
    }
    count_frame(r.counts, f);
    count_frame(r.phases[phase].counts, f);
    r.frames.push_back(std::move(f));
  }
  r.error = stats_of(std::move(all));
  for (std::size_t k = 0; k < 4; ++k) r.markers[k].error = stats_of(std::move(per_marker[k]));
  for (std::size_t p = 0; p < r.phases.size(); ++p)
    r.phases[p].error = stats_of(std::move(per_phase[p]));
  return r;
}

std::string summary_table(const DetectionReport& r) {
  const FrameCounts& c = r.counts;
  std::string out = "| | this run";
  for (const ThesisResult& t : kThesisResults) out += fmt::format(" | thesis, {}", t.video);
  out += " |\n|---|---:|---:|---:|---:|\n";
  const auto row = [&](const std::string& name, const std::string& ours, auto thesis) {
    out += fmt::format("| {} | {}", name, ours);
    for (const ThesisResult& t : kThesisResults) out += " | " + thesis(t);
    out += " |\n";
  };
  row("frames", fmt::format("{}", c.frames),
      [](const ThesisResult& t) { return fmt::format("{}", t.frames); });
  row("one marker missed", count_and_percent(c.one_missed, c.frames),
      [](const ThesisResult& t) { return count_and_percent(t.one_missed, t.frames); });
  row("two or more missed", count_and_percent(c.two_or_more_missed, c.frames),
      [](const ThesisResult& t) { return count_and_percent(t.two_or_more_missed, t.frames); });
  row("wrong detection", count_and_percent(c.wrong, c.frames),
      [](const ThesisResult& t) { return count_and_percent(t.wrong, t.frames); });
  // The thesis counts its kinds of error one after the other: taken as disjoint sets of frames.
  row("frames without error", percent(c.frames - c.with_error, c.frames),
      [](const ThesisResult& t) {
        return percent(t.frames - t.one_missed - t.two_or_more_missed - t.wrong, t.frames);
      });
  row(fmt::format("all visible found within {:g} px", r.options.accurate_px),
      percent(c.detected, c.frames), [](const ThesisResult&) { return std::string("-"); });
  row("centre error RMS / median / p95 / max [px]",
      r.error.count > 0 ? fmt::format("{:.3f} / {:.3f} / {:.3f} / {:.3f}", r.error.rms,
                                      r.error.median, r.error.p95, r.error.max)
                        : std::string("-"),
      [](const ThesisResult&) { return std::string("-"); });
  return out;
}

std::vector<fs::path> write_detection_report(const DetectionReport& r, const fs::path& dir,
                                             const std::string& title) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw Failure(fmt::format("{}: cannot create this folder ({})", dir.string(), ec.message()));
  }
  const fs::path md = dir / "report.md";
  const fs::path timeline = dir / "error_timeline.png";
  const fs::path strip = dir / "found_strip.png";
  write_timeline(r, timeline);
  write_strip(r, strip);

  const EvalOptions& o = r.options;
  std::string text = fmt::format("# {}\n\n", title);
  text += fmt::format(
      "{} frames. A marker must be found when at least {:g} % of its inner square is in view; "
      "it is accurate within {:g} px of the projection of its centre. A wrong detection is a "
      "marker found further than {:g} px (or half the distance to the nearest other marker, "
      "when that is less) from its own truth, or found where it is not in view at all. Centre "
      "errors are taken over the found visible markers that are not wrong detections "
      "({} of them).\n\n",
      r.counts.frames, 100 * o.visible_fraction, o.accurate_px, o.wrong_px, r.error.count);
  text +=
      "## Summary\n\nThis run beside the thesis's three videos (chapter 5.4.1), which were "
      "detected correctly in 90 to 95 % of frames.\n\n";
  text += summary_table(r);
  text += fmt::format(
      "\n## Per marker\n\n| marker | visible | found | predicted | within {:g} px "
      "| further | missed | wrong | RMS [px] | median [px] | p95 [px] | max [px] "
      "|\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
      o.accurate_px);
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSummary& m = r.markers[k];
    text += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                        kMarkerNames[k], m.visible, m.found, m.predicted, m.accurate, m.inaccurate,
                        m.missed, m.wrong, px(m.error.rms, m.error.count),
                        px(m.error.median, m.error.count), px(m.error.p95, m.error.count),
                        px(m.error.max, m.error.count));
  }
  text += fmt::format(
      "\n## Per phase\n\n| phase | frames | one missed | two or more missed | "
      "wrong | all within {:g} px | RMS [px] | p95 [px] | max [px] |\n"
      "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
      o.accurate_px);
  for (const PhaseSummary& p : r.phases) {
    const FrameCounts& c = p.counts;
    text += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                        p.phase.empty() ? "(none)" : p.phase, c.frames, c.one_missed,
                        c.two_or_more_missed, c.wrong, percent(c.detected, c.frames),
                        px(p.error.rms, p.error.count), px(p.error.p95, p.error.count),
                        px(p.error.max, p.error.count));
  }
  text += fmt::format(
      "\n## Plots\n\n![Centre error per marker and frame]({})\n\nThe centre error of each found "
      "marker per frame, on a log scale clipped to 0.01 .. 100 px; the dashed line is the "
      "{:g} px accuracy threshold. The rows above the plot mark the frames with one marker "
      "missed, with two or more missed and with a wrong detection; the shaded bands and their "
      "names are the scenario's phases.\n\n![Outcome per marker and frame]({})\n\nEach "
      "marker's outcome per frame: found within the threshold, found further, missed (not "
      "found, or only predicted, while visible), wrong, or not in view.\n",
      timeline.filename().string(), o.accurate_px, strip.filename().string());

  std::ofstream out(md);
  out << text;
  if (!out) throw Failure(fmt::format("{}: cannot write {}", dir.string(), md.string()));
  return {md, timeline, strip};
}

nlohmann::json report_to_json(const DetectionReport& r) {
  nlohmann::json j = counts_json(r.counts);
  j["options"] = {{"accurate_px", r.options.accurate_px},
                  {"wrong_px", r.options.wrong_px},
                  {"visible_fraction", r.options.visible_fraction}};
  j["error_px"] = stats_json(r.error);
  nlohmann::json markers = nlohmann::json::object();
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSummary& m = r.markers[k];
    markers[std::string(1, kMarkerNames[k])] = {
        {"visible", m.visible},       {"found", m.found},
        {"predicted", m.predicted},   {"accurate", m.accurate},
        {"inaccurate", m.inaccurate}, {"missed", m.missed},
        {"wrong", m.wrong},           {"error_px", stats_json(m.error)}};
  }
  j["markers"] = markers;
  nlohmann::json phases = nlohmann::json::array();
  for (const PhaseSummary& p : r.phases) {
    nlohmann::json e = counts_json(p.counts);
    e["phase"] = p.phase;
    e["error_px"] = stats_json(p.error);
    phases.push_back(e);
  }
  j["phases"] = phases;
  nlohmann::json timeline = nlohmann::json::array();
  for (const FrameEval& f : r.frames) {
    nlohmann::json errors = nlohmann::json::array();
    for (const MarkerFrameEval& m : f.markers) {
      errors.push_back(std::isfinite(m.error_px) ? nlohmann::json(m.error_px) : nlohmann::json());
    }
    timeline.push_back({{"frame", f.frame},
                        {"phase", f.phase},
                        {"visible", f.visible},
                        {"missed", f.missed},
                        {"wrong", f.wrong},
                        {"detected", f.detected},
                        {"error_px", errors}});
  }
  j["timeline"] = timeline;
  nlohmann::json thesis = nlohmann::json::array();
  for (const ThesisResult& t : kThesisResults) {
    thesis.push_back({{"video", t.video},
                      {"frames", t.frames},
                      {"one_missed", t.one_missed},
                      {"two_or_more_missed", t.two_or_more_missed},
                      {"wrong", t.wrong}});
  }
  j["thesis"] = thesis;
  return j;
}

}  // namespace markerservo
