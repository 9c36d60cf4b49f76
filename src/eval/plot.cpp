#include "markerservo/eval/plot.hpp"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

constexpr PlotColour kInk{0.15, 0.15, 0.15};
constexpr PlotColour kGrid{0.88, 0.88, 0.88};
constexpr PlotColour kShade{0.955, 0.955, 0.97};
constexpr double kTitleFont = 15;
constexpr double kFont = 11.5;
constexpr double kSmallFont = 10;

/// A cairo image surface that is written to a PNG.
class Canvas {
 public:
  Canvas(int width, int height)
      : surface_(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height)),
        cr_(cairo_create(surface_)) {
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    colour({1, 1, 1});
    cairo_paint(cr_);
  }
  ~Canvas() {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;

  cairo_t* cr() const { return cr_; }
  void colour(const PlotColour& c) const { cairo_set_source_rgb(cr_, c.r, c.g, c.b); }

  double text_width(const std::string& text, double size) const {
    cairo_set_font_size(cr_, size);
    cairo_text_extents_t e;
    cairo_text_extents(cr_, text.c_str(), &e);
    return e.x_advance;
  }

  /// Text with its baseline at y; align 0 puts x at the left end, 0.5 centre, 1 right end.
  void text(double x, double y, const std::string& text, double size, double align = 0,
            const PlotColour& c = kInk, bool bold = false) const {
    cairo_select_font_face(cr_, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    const double w = text_width(text, size);
    colour(c);
    cairo_move_to(cr_, x - align * w, y);
    cairo_show_text(cr_, text.c_str());
  }

  void rectangle(double x, double y, double w, double h, const PlotColour& c) const {
    colour(c);
    cairo_rectangle(cr_, x, y, w, h);
    cairo_fill(cr_);
  }

  void line(double x0, double y0, double x1, double y1, const PlotColour& c, double width) const {
    colour(c);
    cairo_set_line_width(cr_, width);
    cairo_move_to(cr_, x0, y0);
    cairo_line_to(cr_, x1, y1);
    cairo_stroke(cr_);
  }

  void write(const std::filesystem::path& png) const {
    cairo_surface_flush(surface_);
    const cairo_status_t s = cairo_surface_write_to_png(surface_, png.string().c_str());
    if (s != CAIRO_STATUS_SUCCESS) {
      throw Failure(
          fmt::format("{}: cannot write this PNG ({})", png.string(), cairo_status_to_string(s)));
    }
  }

 private:
  cairo_surface_t* surface_;
  cairo_t* cr_;
};

/// The plot area in pixels and the data range it shows.
struct Area {
  double left, right, top, bottom;  // [px]
  double x_min, x_max, y_min, y_max;
  bool y_log = false;

  double px(double x) const { return left + (x - x_min) / (x_max - x_min) * (right - left); }
  double py(double y) const {
    y = std::clamp(y, y_min, y_max);
    const double f =
        y_log ? (std::log10(y) - std::log10(y_min)) / (std::log10(y_max) - std::log10(y_min))
              : (y - y_min) / (y_max - y_min);
    return bottom - f * (bottom - top);
  }
};

std::string tick_label(double v) {
  if (std::abs(v) < 1e-12) return "0";
  return fmt::format("{:g}", v);
}

/// Legend entries right-aligned on the title's baseline.
void draw_legend(const Canvas& c, double right, double baseline,
                 const std::vector<std::pair<std::string, PlotColour>>& entries) {
  double x = right;
  for (auto it = entries.rbegin(); it != entries.rend(); ++it) {
    const double w = c.text_width(it->first, kFont);
    x -= w;
    c.text(x, baseline, it->first, kFont);
    x -= 16;
    c.rectangle(x, baseline - 9, 11, 11, it->second);
    x -= 14;
  }
}

/// Shaded alternate sections over [top, bottom] with their labels on `label_baseline`, where
/// the band is wide enough for the label.
void draw_sections(const Canvas& c, const Area& a, const std::vector<PlotSection>& sections,
                   double top, double bottom, double label_baseline) {
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const PlotSection& s = sections[i];
    const double x0 = std::max(a.left, a.px(s.x_begin));
    const double x1 = std::min(a.right, a.px(s.x_end));
    if (x1 <= x0) continue;
    if (i % 2 == 1) c.rectangle(x0, top, x1 - x0, bottom - top, kShade);
    if (c.text_width(s.label, kSmallFont) + 4 < x1 - x0) {
      c.text(0.5 * (x0 + x1), label_baseline, s.label, kSmallFont, 0.5, {0.35, 0.35, 0.45});
    }
  }
}

void draw_x_axis(const Canvas& c, const Area& a, const std::string& label, double height) {
  for (const double t : nice_ticks(a.x_min, a.x_max, 10)) {
    const double x = a.px(t);
    c.line(x, a.bottom, x, a.bottom + 4, kInk, 1);
    c.text(x, a.bottom + 17, tick_label(t), kFont, 0.5);
  }
  c.text(0.5 * (a.left + a.right), height - 8, label, kFont, 0.5);
}

void check_size(int width, int height, const std::filesystem::path& png) {
  if (width < 200 || height < 120 || width > 10000 || height > 10000) {
    throw Error(fmt::format("{}: plot size {}x{} must be within 200x120 and 10000x10000",
                            png.string(), width, height));
  }
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1) return {lo};
  const double raw = (hi - lo) / target;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * decade;
  for (const double m : {1.0, 2.0, 5.0}) {
    if (m * decade >= raw) {
      step = m * decade;
      break;
    }
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

void write_line_plot(const LinePlot& p, const std::filesystem::path& png) {
  check_size(p.width, p.height, png);
  if (!(p.x_max > p.x_min) || !(p.y_max > p.y_min) || (p.y_log && !(p.y_min > 0))) {
    throw Error(fmt::format("{}: plot range x [{}, {}], y [{}, {}] is empty{}", png.string(),
                            p.x_min, p.x_max, p.y_min, p.y_max,
                            p.y_log ? " or not positive on a log axis" : ""));
  }
  const Canvas c(p.width, p.height);
  const double events_top = 34;
  const double row = 13;
  const double sections_row = p.sections.empty() ? 0 : 14;
  Area a{70,
         static_cast<double>(p.width) - 20,
         events_top + row * static_cast<double>(p.events.size()) + sections_row + 4,
         static_cast<double>(p.height) - 44,
         p.x_min,
         p.x_max,
         p.y_min,
         p.y_max,
         p.y_log};

  c.text(a.left, 22, p.title, kTitleFont, 0, kInk, true);
  std::vector<std::pair<std::string, PlotColour>> legend;
  for (const LineSeries& s : p.series) {
    if (!s.label.empty()) legend.emplace_back(s.label, s.colour);  // unlabelled: no entry
  }
  draw_legend(c, a.right, 22, legend);
  draw_sections(c, a, p.sections, a.top, a.bottom, a.top - 4);

  // Grid and y ticks: decades (with 2..9 minor ticks) on a log axis, round steps otherwise.
  std::vector<double> y_ticks;
  if (p.y_log) {
    for (double d = std::pow(10.0, std::ceil(std::log10(p.y_min) - 1e-9));
         d <= p.y_max * (1 + 1e-9); d *= 10) {
      y_ticks.push_back(d);
    }
    for (double d = std::pow(10.0, std::floor(std::log10(p.y_min))); d < p.y_max; d *= 10) {
      for (int m = 2; m <= 9; ++m) {
        const double v = m * d;
        if (v > p.y_min && v < p.y_max) c.line(a.left - 3, a.py(v), a.left, a.py(v), kInk, 0.8);
      }
    }
  } else {
    y_ticks = nice_ticks(p.y_min, p.y_max, 6);
  }
  for (const double t : y_ticks) {
    const double y = a.py(t);
    c.line(a.left, y, a.right, y, kGrid, 1);
    c.line(a.left - 5, y, a.left, y, kInk, 1);
    c.text(a.left - 8, y + 4, tick_label(t), kFont, 1);
  }
  for (const double t : nice_ticks(p.x_min, p.x_max, 10))
    c.line(a.px(t), a.top, a.px(t), a.bottom, kGrid, 1);

  cairo_t* cr = c.cr();
  cairo_save(cr);
  const std::array<double, 2> dash{6, 4};
  cairo_set_dash(cr, dash.data(), 2, 0);
  for (const double r : p.y_reference) {
    c.line(a.left, a.py(r), a.right, a.py(r), {0.3, 0.3, 0.3}, 1.2);
    c.text(a.right - 3, a.py(r) - 3, tick_label(r), kSmallFont, 1, {0.3, 0.3, 0.3});
  }
  cairo_restore(cr);

  cairo_save(cr);
  cairo_rectangle(cr, a.left, a.top, a.right - a.left, a.bottom - a.top);
  cairo_clip(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const LineSeries& s : p.series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    c.colour(s.colour);
    cairo_set_line_width(cr, s.width);
    bool open = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.y[i]) || !std::isfinite(s.x[i])) {
        open = false;
        continue;
      }
      const double x = a.px(s.x[i]);
      const double y = a.py(s.y[i]);
      const bool isolated = !open && (i + 1 >= n || !std::isfinite(s.y[i + 1]));
      if (isolated) {
        // A lone point between gaps would be invisible as a line: a dot instead.
        cairo_stroke(cr);
        cairo_arc(cr, x, y, 1.2 * s.width, 0, 2 * std::numbers::pi);
        cairo_fill(cr);
      } else if (open) {
        cairo_line_to(cr, x, y);
      } else {
        cairo_move_to(cr, x, y);
      }
      open = !isolated;
    }
    cairo_stroke(cr);
  }
  cairo_restore(cr);

  for (std::size_t r = 0; r < p.events.size(); ++r) {
    const EventRow& e = p.events[r];
    const double top = events_top + row * static_cast<double>(r);
    c.text(a.left - 8, top + 10, e.label, kSmallFont, 1);
    c.rectangle(a.left, top + 1, a.right - a.left, row - 2, {0.97, 0.97, 0.97});
    const double tick_width = std::max(1.0, (a.right - a.left) / (p.x_max - p.x_min));
    for (std::size_t k = 0; k < e.x.size(); ++k) {
      const double x = e.x[k];
      if (k < e.x_end.size()) {
        // A span: from its start to its end, clipped to the axis, at least a pixel wide.
        const double from = a.px(std::max(x, p.x_min)), to = a.px(std::min(e.x_end[k], p.x_max));
        if (to >= from - 1) c.rectangle(from, top + 1, std::max(1.0, to - from), row - 2, e.colour);
        continue;
      }
      if (x < p.x_min || x > p.x_max) continue;
      c.rectangle(a.px(x) - 0.5 * tick_width, top + 1, tick_width, row - 2, e.colour);
    }
  }

  c.line(a.left, a.top, a.left, a.bottom, kInk, 1);
  c.line(a.left, a.bottom, a.right, a.bottom, kInk, 1);
  draw_x_axis(c, a, p.x_label, p.height);
  cairo_save(cr);
  cairo_translate(cr, 16, 0.5 * (a.top + a.bottom));
  cairo_rotate(cr, -std::numbers::pi / 2);
  c.text(0, 0, p.y_label, kFont, 0.5);
  cairo_restore(cr);
  c.write(png);
}

void write_strip_chart(const StripChart& s, const std::filesystem::path& png) {
  check_size(s.width, s.height, png);
  if (s.rows.size() != s.row_labels.size() || s.rows.empty()) {
    throw Error(
        fmt::format("{}: strip chart has {} rows and {} row labels; need as many, at least one",
                    png.string(), s.rows.size(), s.row_labels.size()));
  }
  const std::size_t cells = s.rows.front().size();
  for (const auto& r : s.rows) {
    if (r.size() != cells) {
      throw Error(fmt::format("{}: strip chart rows differ in length ({} and {} cells)",
                              png.string(), cells, r.size()));
    }
    for (const std::uint8_t state : r) {
      if (state >= s.legend.size()) {
        throw Error(fmt::format("{}: strip state {} is not in the legend of {} states",
                                png.string(), state, s.legend.size()));
      }
    }
  }
  const Canvas c(s.width, s.height);
  const double sections_row = s.sections.empty() ? 0 : 16;
  const double n = std::max<double>(1.0, static_cast<double>(cells));
  const Area a{70,
               static_cast<double>(s.width) - 20,
               36 + sections_row,
               static_cast<double>(s.height) - 44,
               s.x_first,
               s.x_first + n,
               0,
               1,
               false};
  c.text(a.left, 22, s.title, kTitleFont, 0, kInk, true);
  std::vector<std::pair<std::string, PlotColour>> legend;
  for (const StripState& st : s.legend) legend.emplace_back(st.label, st.colour);
  draw_legend(c, a.right, 22, legend);
  draw_sections(c, a, s.sections, a.top - sections_row, a.top, a.top - 4);

  const double row_height = (a.bottom - a.top) / static_cast<double>(s.rows.size());
  for (std::size_t r = 0; r < s.rows.size(); ++r) {
    const double top = a.top + row_height * static_cast<double>(r);
    const auto& states = s.rows[r];
    c.text(a.left - 8, top + 0.5 * row_height + 4, s.row_labels[r], kFont, 1, kInk, true);
    // Runs of one state as one rectangle: fewer, crisper shapes than a cell each.
    for (std::size_t i = 0; i < states.size();) {
      std::size_t j = i + 1;
      while (j < states.size() && states[j] == states[i]) ++j;
      const double x0 = a.px(s.x_first + static_cast<double>(i));
      const double x1 = a.px(s.x_first + static_cast<double>(j));
      c.rectangle(x0, top + 2, std::max(1.0, x1 - x0), row_height - 4, s.legend[states[i]].colour);
      i = j;
    }
  }
  for (const PlotSection& sec : s.sections) {
    const double x = a.px(sec.x_begin);
    if (x > a.left + 0.5) c.line(x, a.top - sections_row, x, a.bottom, {0.45, 0.45, 0.5}, 0.8);
  }
  c.line(a.left, a.bottom, a.right, a.bottom, kInk, 1);
  draw_x_axis(c, a, s.x_label, s.height);
  c.write(png);
}

void write_bar_chart(const BarChart& b, const std::filesystem::path& png) {
  check_size(b.width, b.height, png);
  if (b.panels.empty() || b.series.empty() || b.colours.size() != b.series.size()) {
    throw Error(
        fmt::format("{}: bar chart has {} panels, {} series and {} colours; needs a "
                    "panel, a series and a colour per series",
                    png.string(), b.panels.size(), b.series.size(), b.colours.size()));
  }
  for (const BarPanel& p : b.panels) {
    if (!(p.y_max > 0) || p.values.size() != p.groups.size()) {
      throw Error(
          fmt::format("{}: bar panel \"{}\" has y_max {} and {} values for {} groups; "
                      "needs y_max > 0 and a value list per group",
                      png.string(), p.y_label, p.y_max, p.values.size(), p.groups.size()));
    }
    for (const std::vector<double>& v : p.values) {
      if (v.size() != b.series.size()) {
        throw Error(fmt::format("{}: bar panel \"{}\" has a group of {} values for {} series",
                                png.string(), p.y_label, v.size(), b.series.size()));
      }
    }
  }
  const Canvas c(b.width, b.height);
  c.text(20, 22, b.title, kTitleFont, 0, kInk, true);
  std::vector<std::pair<std::string, PlotColour>> legend;
  for (std::size_t i = 0; i < b.series.size(); ++i) legend.emplace_back(b.series[i], b.colours[i]);
  draw_legend(c, static_cast<double>(b.width) - 20, 22, legend);

  const double panel_width = static_cast<double>(b.width) / static_cast<double>(b.panels.size());
  for (std::size_t k = 0; k < b.panels.size(); ++k) {
    const BarPanel& p = b.panels[k];
    const double x0 = panel_width * static_cast<double>(k);
    const Area a{x0 + 70, x0 + panel_width - 15, 50, static_cast<double>(b.height) - 44, 0, 1, 0,
                 p.y_max};
    for (const double t : nice_ticks(0, p.y_max, 5)) {
      const double y = a.py(t);
      c.line(a.left, y, a.right, y, kGrid, 1);
      c.line(a.left - 5, y, a.left, y, kInk, 1);
      c.text(a.left - 8, y + 4, tick_label(t), kFont, 1);
    }
    const double groups = std::max<double>(1.0, static_cast<double>(p.groups.size()));
    const double group_width = (a.right - a.left) / groups;
    const double bar = 0.8 * group_width / static_cast<double>(b.series.size());
    for (std::size_t g = 0; g < p.groups.size(); ++g) {
      const double g0 = a.left + group_width * (static_cast<double>(g) + 0.1);
      for (std::size_t s = 0; s < b.series.size(); ++s) {
        const double v = p.values[g][s];
        const double bx = g0 + bar * static_cast<double>(s);
        if (!std::isfinite(v)) {
          c.text(bx + 0.5 * bar, a.bottom - 4, "-", kSmallFont, 0.5);
          continue;
        }
        const double top = a.py(std::max(0.0, v));
        c.rectangle(bx + 1, top, bar - 2, a.bottom - top, b.colours[s]);
        c.text(bx + 0.5 * bar, top - 3, fmt::format(fmt::runtime(p.value_format), v), kSmallFont,
               0.5);
      }
      c.text(a.left + group_width * (static_cast<double>(g) + 0.5), a.bottom + 17, p.groups[g],
             kFont, 0.5);
    }
    c.line(a.left, a.top, a.left, a.bottom, kInk, 1);
    c.line(a.left, a.bottom, a.right, a.bottom, kInk, 1);
    cairo_t* cr = c.cr();
    cairo_save(cr);
    cairo_translate(cr, x0 + 16, 0.5 * (a.top + a.bottom));
    cairo_rotate(cr, -std::numbers::pi / 2);
    c.text(0, 0, p.y_label, kFont, 0.5);
    cairo_restore(cr);
  }
  c.write(png);
}

}  // namespace markerservo
