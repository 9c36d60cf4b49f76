#include "markerservo/board_print/board_print.hpp"

#include <cairo-pdf.h>
#include <cairo.h>
#include <fmt/format.h>
#include <png.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/core/tag_codes.hpp"

namespace markerservo {
namespace {

// Every length below is in millimetres on the page, y down, origin at the top-left corner.
constexpr double kMmPerInch = 25.4;
constexpr double kPointsPerMm = 72.0 / kMmPerInch;
constexpr double kA4Short = 210.0;
constexpr double kA4Long = 297.0;
constexpr double kMargin = 15.0;

// The notes under the plate: scale bar, its tick labels, then the wrapped print note.
constexpr double kBarGap = 7.0;        // plate bottom to the bar's line
constexpr double kTickLong = 4.0;      // every 10 mm
constexpr double kTickMid = 2.8;       // every 5 mm
constexpr double kTickShort = 1.8;     // every 1 mm
constexpr double kTickFont = 2.2;      // em of the tick labels
constexpr double kTickLabelGap = 2.8;  // long tick end to the labels' baseline
constexpr double kNoteGap = 5.0;       // tick labels' baseline to the note's first baseline
constexpr double kNoteFont = 3.0;
constexpr double kNoteLine = 4.2;
constexpr double kBarOverhang = 12.0;  // room for the "0" and "<N> mm" labels beyond the bar
// Room kept for three note lines when choosing the page.
constexpr double kNotesHeight =
    kBarGap + kTickLong + kTickLabelGap + kNoteGap + 2 * kNoteLine + 1.0;

constexpr double kNameFont = 5.0;  // em of the marker names
constexpr double kNameGap = 1.5;   // clearance between a name and any square or the plate edge
constexpr double kCutLine = 0.25;  // width of the plate outline
constexpr double kBarLine = 0.15;

constexpr Rgb kPaper{255, 255, 255};
constexpr Rgb kCutColour{32, 32, 32};
constexpr Rgb kNameColour{64, 64, 64};
constexpr Rgb kInk{0, 0, 0};

struct Page {
  double width, height;  // [mm]
};

struct Box;

/// What is printed: a plate of `width` x `height` with its cut line, what `draw` puts on it
/// (in millimetres, given the plate's box on the page), then the scale bar and the note.
struct Sheet {
  double width, height;  // the plate [mm]
  Rgb plate;
  std::function<void(cairo_t*, const Box&)> draw;
  std::string note;
  std::string title;  // the PDF's
};

struct Box {
  double x0, y0, x1, y1;  // [mm]
  [[nodiscard]] bool overlaps(const Box& o) const {
    return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
  }
  [[nodiscard]] bool inside(const Box& o) const {
    return x0 >= o.x0 && x1 <= o.x1 && y0 >= o.y0 && y1 <= o.y1;
  }
};

void check_options(const BoardPrintOptions& options) {
  const auto check = [](const char* key, double value, double lo, double hi) {
    // Written so that NaN fails too.
    if (!(value >= lo && value <= hi)) {
      throw Error(fmt::format("{} = {:g}: must be a number in [{:g}, {:g}]", key, value, lo, hi));
    }
  };
  check("dpi", options.dpi, 50.0, 2400.0);
  check("scale_bar_mm", options.scale_bar_mm, 10.0, 250.0);
}

// A length in metres as millimetres rounded to 0.1 mm, without a trailing ".0".
std::string mm_text(double metres) { return fmt::format("{:g}", std::round(metres * 1e4) / 10.0); }

Page choose_page(const Sheet& sheet, const BoardPrintOptions& options) {
  const double need_w = std::max(sheet.width, options.scale_bar_mm + kBarOverhang) + 2 * kMargin;
  const double need_h = sheet.height + kNotesHeight + 2 * kMargin;
  if (need_w <= kA4Short && need_h <= kA4Long) return {kA4Short, kA4Long};
  if (need_w <= kA4Long && need_h <= kA4Short) return {kA4Long, kA4Short};
  return {need_w, need_h};
}

void set_colour(cairo_t* cr, const Rgb& c) {
  cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0);
}

void fill_square(cairo_t* cr, double cx, double cy, double side, const Rgb& c) {
  set_colour(cr, c);
  cairo_rectangle(cr, cx - side / 2, cy - side / 2, side, side);
  cairo_fill(cr);
}

void line(cairo_t* cr, double x0, double y0, double x1, double y1) {
  cairo_move_to(cr, x0, y0);
  cairo_line_to(cr, x1, y1);
  cairo_stroke(cr);
}

void show_text_centred(cairo_t* cr, const std::string& text, double cx, double baseline) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  cairo_move_to(cr, cx - e.x_advance / 2, baseline);
  cairo_show_text(cr, text.c_str());
}

// Greedy wrap at "; " so that each line keeps whole clauses and fits `width`.
std::vector<std::string> wrap_note(cairo_t* cr, const std::string& note, double width) {
  std::vector<std::string> clauses;
  for (std::size_t start = 0; start < note.size();) {
    const std::size_t end = note.find("; ", start);
    clauses.push_back(note.substr(start, end == std::string::npos ? end : end + 1 - start));
    start = end == std::string::npos ? note.size() : end + 2;
  }
  std::vector<std::string> lines;
  for (const std::string& clause : clauses) {
    cairo_text_extents_t e;
    const std::string joined = lines.empty() ? clause : lines.back() + " " + clause;
    cairo_text_extents(cr, joined.c_str(), &e);
    if (lines.empty() || e.x_advance > width) {
      lines.push_back(clause);
    } else {
      lines.back() = joined;
    }
  }
  return lines;
}

std::string print_note(const BoardModel& board, const BoardPrintOptions& options) {
  const auto& m = board.markers;
  const std::string filter =
      board.filter_size > 0 ? fmt::format(", filter {} mm", mm_text(board.filter_size)) : "";
  const std::string squares =
      is_tag_board(board.kind)
          ? fmt::format("{} tags {}, {}, {}, {}, {} mm", tag_codes_name(board), m[0].id, m[1].id,
                        m[2].id, m[3].id, mm_text(board.outer_size))
          : fmt::format("inner {} mm, outer {} mm{}", mm_text(board.inner_size),
                        mm_text(board.outer_size), filter);
  return fmt::format(
      "markerservo board '{}': print at 100 % (no fit-to-page); the bar must measure {:g} mm; "
      "{}, marker spacing {} x {} mm",
      board.name, options.scale_bar_mm, squares,
      mm_text(std::abs(m[1].position.x() - m[0].position.x())),
      mm_text(std::abs(m[3].position.y() - m[0].position.y())));
}

// Puts a marker's name beside its largest square, preferring the side toward the plate
// centre, on the first spot that stays on the plate and clear of every square.
void draw_name(cairo_t* cr, const BoardModel& board, std::size_t index, double plate_cx,
               double plate_cy, const Box& plate) {
  const double extent = board.marker_extent() * 1e3;
  const auto centre = [&](std::size_t i) {
    return std::array<double, 2>{plate_cx + board.markers[i].position.x() * 1e3,
                                 plate_cy + board.markers[i].position.y() * 1e3};
  };
  const auto [mx, my] = centre(index);
  const std::string name(1, board.markers[index].name);
  cairo_text_extents_t e;
  cairo_text_extents(cr, name.c_str(), &e);

  const double toward_x = mx > plate_cx ? -1.0 : 1.0;
  const double toward_y = my > plate_cy ? -1.0 : 1.0;
  const std::array<std::array<double, 2>, 4> directions{
      {{toward_x, 0}, {0, toward_y}, {-toward_x, 0}, {0, -toward_y}}};
  const Box usable{plate.x0 + kNameGap, plate.y0 + kNameGap, plate.x1 - kNameGap,
                   plate.y1 - kNameGap};
  for (const auto& [dx, dy] : directions) {
    const double cx = mx + dx * (extent / 2 + kNameGap + e.width / 2);
    const double cy = my + dy * (extent / 2 + kNameGap + e.height / 2);
    const Box label{cx - e.width / 2, cy - e.height / 2, cx + e.width / 2, cy + e.height / 2};
    bool clear = label.inside(usable);
    for (std::size_t i = 0; i < board.markers.size() && clear; ++i) {
      const auto [ox, oy] = centre(i);
      const double r = extent / 2 + kNameGap / 2;
      clear = !label.overlaps({ox - r, oy - r, ox + r, oy + r});
    }
    if (clear) {
      set_colour(cr, kNameColour);
      cairo_move_to(cr, label.x0 - e.x_bearing, label.y0 - e.y_bearing);
      cairo_show_text(cr, name.c_str());
      return;
    }
  }
  // No clear spot: leave the marker unnamed rather than print over a square.
}

// Ruler ticks hang from a line; a tick is a stroke centred on its millimetre, so tick
// centres are exactly 1 mm apart.
void draw_scale_bar(cairo_t* cr, double length, double x0, double y0) {
  set_colour(cr, kInk);
  cairo_set_line_width(cr, kBarLine);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  line(cr, x0 - kBarLine / 2, y0, x0 + length + kBarLine / 2, y0);
  const int whole = static_cast<int>(std::floor(length + 1e-9));
  for (int i = 0; i <= whole; ++i) {
    const double tick = i % 10 == 0 ? kTickLong : (i % 5 == 0 ? kTickMid : kTickShort);
    line(cr, x0 + i, y0, x0 + i, y0 + tick);
  }
  if (length - whole > 1e-9) line(cr, x0 + length, y0, x0 + length, y0 + kTickLong);

  cairo_set_font_size(cr, kTickFont);
  const double baseline = y0 + kTickLong + kTickLabelGap;
  for (int i = 0; i + 5 < length; i += 10) {
    show_text_centred(cr, fmt::format("{}", i), x0 + i, baseline);
  }
  // The last number sits on its tick like the others; the unit follows it.
  show_text_centred(cr, fmt::format("{:g}", length), x0 + length, baseline);
  cairo_show_text(cr, " mm");
}

// Draws the whole page on `cr`, whose user unit must be 1 mm.
void draw_page(cairo_t* cr, const Sheet& sheet, const BoardPrintOptions& options,
               const Page& page) {
  // Text is measured for layout; unhinted metrics make the PNG and the PDF lay out alike.
  cairo_font_options_t* font_options = cairo_font_options_create();
  cairo_font_options_set_hint_metrics(font_options, CAIRO_HINT_METRICS_OFF);
  cairo_font_options_set_hint_style(font_options, CAIRO_HINT_STYLE_NONE);
  cairo_set_font_options(cr, font_options);
  cairo_font_options_destroy(font_options);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

  set_colour(cr, kPaper);
  cairo_paint(cr);

  const double note_width = page.width - 2 * kMargin;
  cairo_set_font_size(cr, kNoteFont);
  const std::vector<std::string> note = wrap_note(cr, sheet.note, note_width);
  const double notes_h = kNotesHeight + (static_cast<double>(note.size()) - 3.0) * kNoteLine;
  const double top = std::max(kMargin, (page.height - sheet.height - notes_h) / 2);
  const Box plate{(page.width - sheet.width) / 2, top, (page.width + sheet.width) / 2,
                  top + sheet.height};
  const double plate_cx = (plate.x0 + plate.x1) / 2;

  set_colour(cr, sheet.plate);
  cairo_rectangle(cr, plate.x0, plate.y0, sheet.width, sheet.height);
  cairo_fill(cr);

  sheet.draw(cr, plate);

  // The cut line is centred on the plate edge, so cutting along its middle gives true size.
  set_colour(cr, kCutColour);
  cairo_set_line_width(cr, kCutLine);
  cairo_rectangle(cr, plate.x0, plate.y0, sheet.width, sheet.height);
  cairo_stroke(cr);

  const double bar_y = plate.y1 + kBarGap;
  draw_scale_bar(cr, options.scale_bar_mm, plate_cx - options.scale_bar_mm / 2, bar_y);

  set_colour(cr, kInk);
  cairo_set_font_size(cr, kNoteFont);
  double baseline = bar_y + kTickLong + kTickLabelGap + kNoteGap;
  for (const std::string& text : note) {
    show_text_centred(cr, text, page.width / 2, baseline);
    baseline += kNoteLine;
  }
}

// The markers and their names on the plate.
/// Adds the ink cells of a tag's code (tag_cells: 0 for ink) to the path, as a square of
/// `side` [mm] centred on (cx, cy), row 0 at the top; the caller fills it.
void add_code_cells(cairo_t* cr, const cv::Mat& cells, double cx, double cy, double side) {
  const int n = cells.rows;
  const double cell = side / n;
  const double left = cx - side / 2;
  const double top = cy - side / 2;
  for (int row = 0; row < n; ++row) {
    for (int col = 0; col < n; ++col) {
      if (cells.at<std::uint8_t>(row, col) == 0) {
        cairo_rectangle(cr, left + col * cell, top + row * cell, cell, cell);
      }
    }
  }
}

void draw_markers(cairo_t* cr, const BoardModel& board, const Box& plate) {
  const double plate_cx = (plate.x0 + plate.x1) / 2;
  const double plate_cy = (plate.y0 + plate.y1) / 2;
  // Squares are pixel-exact in the PNG: no blended rim of a third colour between two.
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (const MarkerSpec& m : board.markers) {
    const double cx = plate_cx + m.position.x() * 1e3;
    const double cy = plate_cy + m.position.y() * 1e3;
    if (is_tag_board(board.kind)) {
      // The tag as its library draws its code, row 0 towards the board's -y, as synth renders it.
      set_colour(cr, kInk);
      add_code_cells(cr, tag_cells(board, m.id), cx, cy, board.outer_size * 1e3);
      cairo_fill(cr);
      continue;
    }
    if (board.filter_size > 0 && m.filter) {
      fill_square(cr, cx, cy, board.filter_size * 1e3, board.colour(*m.filter).print);
    }
    fill_square(cr, cx, cy, board.outer_size * 1e3, board.colour(m.outer).print);
    fill_square(cr, cx, cy, board.inner_size * 1e3, board.colour(m.inner).print);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
  cairo_set_font_size(cr, kNameFont);
  for (std::size_t i = 0; i < board.markers.size(); ++i) {
    draw_name(cr, board, i, plate_cx, plate_cy, plate);
  }
}

Sheet board_sheet(const BoardModel& board, const BoardPrintOptions& options) {
  return {board.width * 1e3,
          board.height * 1e3,
          board.plate,
          [&board](cairo_t* cr, const Box& plate) { draw_markers(cr, board, plate); },
          print_note(board, options),
          fmt::format("markerservo board '{}'", board.name)};
}

// A calibration target's points span [0, x_max] x [0, y_max] [mm]; the sheet adds a quiet
// margin of 1.5 spacings around them (half a square beyond a chessboard's outer squares), as
// synth's calibration views show it.
double target_x_max_mm(const CalibrationTarget& t) {
  const int steps =
      t.pattern == TargetPattern::asymmetric_circles ? 2 * t.columns - 1 : t.columns - 1;
  return steps * t.spacing * 1e3;
}

std::string target_note(const CalibrationTarget& t, const BoardPrintOptions& options) {
  const std::string name(enum_name(t.pattern));
  std::string what;
  std::string flags;
  switch (t.pattern) {
    case TargetPattern::chessboard:
      what = fmt::format("{} x {} inner corners, squares {} mm", t.columns, t.rows,
                         mm_text(t.spacing));
      break;
    case TargetPattern::charuco:
      what = fmt::format("{} x {} inner corners, squares {} mm, ArUco {} codes {} mm", t.columns,
                         t.rows, mm_text(t.spacing), enum_name(t.dictionary),
                         mm_text(t.spacing * t.marker_ratio));
      flags = fmt::format(" --dictionary {} --marker-ratio {:g}", enum_name(t.dictionary),
                          t.marker_ratio);
      break;
    case TargetPattern::circles:
    case TargetPattern::asymmetric_circles:
      what = fmt::format("{} x {} dots {} mm across, {} mm apart", t.columns, t.rows,
                         mm_text(dot_diameter(t)), mm_text(t.spacing));
      break;
  }
  return fmt::format(
      "markerservo {}: {}; print at 100 % (no fit-to-page); the bar must measure {:g} mm; keep "
      "it flat (glue it on card); calibrate-camera --pattern {} --rows {} --columns {} "
      "--square-mm {}{}",
      name, what, options.scale_bar_mm, name, t.rows, t.columns, mm_text(t.spacing), flags);
}

Sheet target_sheet(const CalibrationTarget& target, const BoardPrintOptions& options) {
  check_target(target);
  const double s = target.spacing * 1e3;
  const double margin = 1.5 * s;
  const double width = target_x_max_mm(target) + 2 * margin;
  const double height = (target.rows - 1) * s + 2 * margin;
  const auto draw = [target, s, margin](cairo_t* cr, const Box& plate) {
    // The first point's place on the page.
    const double x0 = plate.x0 + margin;
    const double y0 = plate.y0 + margin;
    set_colour(cr, kInk);
    if (target.pattern == TargetPattern::chessboard || target.pattern == TargetPattern::charuco) {
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
      // (columns + 1) x (rows + 1) squares; the inner corners are the points, as the renderer
      // (synth/calibration_views.cpp) colours them.
      for (int i = -1; i < target.columns; ++i) {
        for (int j = -1; j < target.rows; ++j) {
          if (!black_square(i, j)) continue;
          cairo_rectangle(cr, x0 + i * s, y0 + j * s, s, s);
        }
      }
      // ChArUco: OpenCV's drawing of each code, cell by cell, in its white square.
      for (const CharucoMarker& m : charuco_markers(target)) {
        add_code_cells(cr, m.cells, x0 + m.centre.x * 1e3, y0 + m.centre.y * 1e3, m.side * 1e3);
      }
      cairo_fill(cr);
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
      return;
    }
    const double r = dot_diameter(target) * 1e3 / 2;
    for (const cv::Point3f& p : target_points(target)) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, x0 + p.x * 1e3, y0 + p.y * 1e3, r, 0, 2 * std::numbers::pi);
    }
    cairo_fill(cr);
  };
  return {width,
          height,
          kPaper,
          draw,
          target_note(target, options),
          fmt::format("markerservo {} calibration target", enum_name(target.pattern))};
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;
using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

[[noreturn]] void throw_unwritable(const std::filesystem::path& path, const std::string& why) {
  throw Failure(fmt::format("{}: cannot write this file ({})", path.string(), why));
}

FilePtr open_for_writing(const std::filesystem::path& path) {
  FilePtr file(std::fopen(path.c_str(), "wb"));
  if (!file) throw_unwritable(path, std::strerror(errno));
  return file;
}

struct PngFailure {
  std::array<char, 256> message{};
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
  std::snprintf(failure->message.data(), failure->message.size(), "%s", message);
  png_longjmp(png, 1);
}

void on_png_warning(png_structp /*png*/, png_const_charp /*message*/) {}

// libpng reports errors by longjmp, so only trivially destructible objects live here.
bool write_png_rows(std::FILE* file, cairo_surface_t* image, png_uint_32 pixels_per_metre,
                    PngFailure& failure) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &failure, on_png_error, on_png_warning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  const auto width = static_cast<png_uint_32>(cairo_image_surface_get_width(image));
  const auto height = static_cast<png_uint_32>(cairo_image_surface_get_height(image));
  const auto stride = static_cast<std::size_t>(cairo_image_surface_get_stride(image));
  const unsigned char* data = cairo_image_surface_get_data(image);
  png_init_io(png, file);
  png_set_IHDR(png, info, width, height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_pHYs(png, info, pixels_per_metre, pixels_per_metre, PNG_RESOLUTION_METER);
  png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
  png_write_info(png, info);
  // Cairo's RGB24 pixel is a native-endian 0x00RRGGBB word: drop the pad byte in place.
  if constexpr (std::endian::native == std::endian::little) {
    png_set_bgr(png);
    png_set_filler(png, 0, PNG_FILLER_AFTER);
  } else {
    png_set_filler(png, 0, PNG_FILLER_BEFORE);
  }
  for (png_uint_32 y = 0; y < height; ++y) png_write_row(png, data + y * stride);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

cairo_status_t write_to_file(void* closure, const unsigned char* data, unsigned int length) {
  return std::fwrite(data, 1, length, static_cast<std::FILE*>(closure)) == length
             ? CAIRO_STATUS_SUCCESS
             : CAIRO_STATUS_WRITE_ERROR;
}

}  // namespace

void write_sheet_png(const Sheet& sheet, const std::filesystem::path& path,
                     const BoardPrintOptions& options) {
  check_options(options);
  const Page page = choose_page(sheet, options);
  const double px_per_mm = options.dpi / kMmPerInch;
  SurfacePtr image(cairo_image_surface_create(
                       CAIRO_FORMAT_RGB24, static_cast<int>(std::lround(page.width * px_per_mm)),
                       static_cast<int>(std::lround(page.height * px_per_mm))),
                   cairo_surface_destroy);
  if (cairo_surface_status(image.get()) != CAIRO_STATUS_SUCCESS) {
    throw Error(fmt::format("dpi = {:g}: a {:g} x {:g} mm page is too large an image ({})",
                            options.dpi, page.width, page.height,
                            cairo_status_to_string(cairo_surface_status(image.get()))));
  }
  {
    ContextPtr cr(cairo_create(image.get()), cairo_destroy);
    cairo_scale(cr.get(), px_per_mm, px_per_mm);
    draw_page(cr.get(), sheet, options, page);
  }
  cairo_surface_flush(image.get());

  FilePtr file = open_for_writing(path);
  PngFailure failure;
  const auto ppm = static_cast<png_uint_32>(std::lround(options.dpi / (kMmPerInch / 1e3)));
  const bool written = write_png_rows(file.get(), image.get(), ppm, failure);
  const bool closed = std::fclose(file.release()) == 0;
  if (!written || !closed) {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
    throw_unwritable(path, written ? std::strerror(errno) : failure.message.data());
  }
}

void write_sheet_pdf(const Sheet& sheet, const std::filesystem::path& path,
                     const BoardPrintOptions& options) {
  check_options(options);
  const Page page = choose_page(sheet, options);
  FilePtr file = open_for_writing(path);
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  {
    SurfacePtr pdf(
        cairo_pdf_surface_create_for_stream(write_to_file, file.get(), page.width * kPointsPerMm,
                                            page.height * kPointsPerMm),
        cairo_surface_destroy);
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_TITLE, sheet.title.c_str());
    cairo_pdf_surface_set_metadata(pdf.get(), CAIRO_PDF_METADATA_CREATOR, "markerservo");
    {
      ContextPtr cr(cairo_create(pdf.get()), cairo_destroy);
      cairo_scale(cr.get(), kPointsPerMm, kPointsPerMm);
      draw_page(cr.get(), sheet, options, page);
      cairo_show_page(cr.get());
    }
    cairo_surface_finish(pdf.get());
    status = cairo_surface_status(pdf.get());
  }
  const bool closed = std::fclose(file.release()) == 0;
  if (status != CAIRO_STATUS_SUCCESS || !closed) {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
    throw_unwritable(path, status != CAIRO_STATUS_SUCCESS ? cairo_status_to_string(status)
                                                          : std::strerror(errno));
  }
}

Eigen::Vector2d board_page_size_mm(const BoardModel& board, const BoardPrintOptions& options) {
  const Page page = choose_page(board_sheet(board, options), options);
  return {page.width, page.height};
}

void write_board_png(const BoardModel& board, const std::filesystem::path& path,
                     const BoardPrintOptions& options) {
  write_sheet_png(board_sheet(board, options), path, options);
}

void write_board_pdf(const BoardModel& board, const std::filesystem::path& path,
                     const BoardPrintOptions& options) {
  write_sheet_pdf(board_sheet(board, options), path, options);
}

Eigen::Vector2d target_page_size_mm(const CalibrationTarget& target,
                                    const BoardPrintOptions& options) {
  const Page page = choose_page(target_sheet(target, options), options);
  return {page.width, page.height};
}

void write_target_png(const CalibrationTarget& target, const std::filesystem::path& path,
                      const BoardPrintOptions& options) {
  write_sheet_png(target_sheet(target, options), path, options);
}

void write_target_pdf(const CalibrationTarget& target, const std::filesystem::path& path,
                      const BoardPrintOptions& options) {
  write_sheet_pdf(target_sheet(target, options), path, options);
}

}  // namespace markerservo
