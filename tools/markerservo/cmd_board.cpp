// `markerservo board`: writes the printable board as a PNG and a PDF at true scale.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "common.hpp"
#include "markerservo/board_print/board_print.hpp"

namespace markerservo::cli {
namespace {

struct BoardArgs {
  ConfigOption config;
  std::string png = "board.png";
  std::string pdf = "board.pdf";
  BoardPrintOptions print;
  TargetArgs target{"markers"};
};

std::string paper_name(double width_mm, double height_mm) {
  const auto near = [](double a, double b) { return std::abs(a - b) < 0.5; };
  if (near(width_mm, 210) && near(height_mm, 297)) return " (A4 portrait)";
  if (near(width_mm, 297) && near(height_mm, 210)) return " (A4 landscape)";
  return " (larger than A4)";
}

/// `board --pattern chessboard|circles|asymmetric_circles|charuco`: the camera calibration's
/// target.
int run_target(const BoardArgs& args) {
  const CalibrationTarget target = target_of(args.target);
  for_keys({{"--dpi", "dpi"}, {"--scale-bar-mm", "scale_bar_mm"}}, [&] {
    for_flags({{"--png", args.png}}, [&] { write_target_png(target, args.png, args.print); });
    for_flags({{"--pdf", args.pdf}}, [&] { write_target_pdf(target, args.pdf, args.print); });
  });
  const Eigen::Vector2d page = target_page_size_mm(target, args.print);
  fmt::print("wrote {} ({:g} dpi)\nwrote {}\n", args.png, args.print.dpi, args.pdf);
  fmt::print("a {}\n", describe_target(target));
  fmt::print("page {:.0f} x {:.0f} mm{}\n", page.x(), page.y(), paper_name(page.x(), page.y()));
  fmt::print(
      "print at 100 % (no fit-to-page), check that the scale bar measures {:g} mm, keep it "
      "flat; then: markerservo calibrate-camera --pattern {} --rows {} --columns {} "
      "--square-mm {:g}{} ...\n",
      args.print.scale_bar_mm, args.target.pattern, target.rows, target.columns,
      args.target.square_mm,
      target.pattern == TargetPattern::charuco
          ? fmt::format(" --dictionary {} --marker-ratio {:g}", args.target.dictionary,
                        target.marker_ratio)
          : std::string());
  return 0;
}

int run_board(const BoardArgs& args) {
  if (args.target.pattern != "markers") return run_target(args);
  const Config config = config_or_default(args.config.path);
  // The library names the option's key ("dpi = 20: ...") or the file; the user sees the flag.
  for_keys({{"--dpi", "dpi"}, {"--scale-bar-mm", "scale_bar_mm"}}, [&] {
    for_flags({{"--png", args.png}}, [&] { write_board_png(config.board, args.png, args.print); });
    for_flags({{"--pdf", args.pdf}}, [&] { write_board_pdf(config.board, args.pdf, args.print); });
  });

  const Eigen::Vector2d page = board_page_size_mm(config.board, args.print);
  fmt::print("wrote {} ({:g} dpi)\nwrote {}\n", args.png, args.print.dpi, args.pdf);
  fmt::print("page {:.0f} x {:.0f} mm{}\n", page.x(), page.y(), paper_name(page.x(), page.y()));
  fmt::print("print at 100 % (no fit-to-page) and check that the scale bar measures {:g} mm\n",
             args.print.scale_bar_mm);
  return 0;
}

}  // namespace

Action add_board(CLI::App& app) {
  auto args = std::make_shared<BoardArgs>();
  CLI::App* sub = app.add_subcommand(
      "board",
      "Write the board to print at true scale: a PNG whose pHYs chunk carries the dpi and a "
      "vector PDF, each with the plate's cut line, the markers, their names and a scale bar.");
  sub->add_option("--config", args->config.path,
                  "configuration file whose `board` and `colours` to print (default: built-in)")
      ->type_name("PATH");
  sub->add_option("--png", args->png, "PNG file to write")
      ->type_name("PATH")
      ->capture_default_str();
  sub->add_option("--pdf", args->pdf, "PDF file to write")
      ->type_name("PATH")
      ->capture_default_str();
  sub->add_option("--dpi", args->print.dpi, "PNG resolution [dots per inch], 50..2400")
      ->capture_default_str();
  sub->add_option("--scale-bar-mm", args->print.scale_bar_mm,
                  "length of the printed scale bar [mm], 10..250")
      ->capture_default_str();
  std::vector<std::string> patterns{"markers"};
  for (const std::string& name : enum_name_list<TargetPattern>()) patterns.push_back(name);
  sub->add_option("--pattern", args->target.pattern,
                  "markers: the marker board of the config; or a camera calibration target "
                  "(markerservo calibrate-camera): chessboard, circles, asymmetric_circles, "
                  "charuco, sized by --rows, --columns and --square-mm (charuco: also "
                  "--dictionary and --marker-ratio)")
      ->capture_default_str()
      ->check(CLI::IsMember(patterns));
  add_target_size_options(sub, args->target);
  return [args] { return run_board(*args); };
}

}  // namespace markerservo::cli
