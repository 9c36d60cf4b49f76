// `markerservo board`: writes the printable board as a PNG and a PDF at true scale.
#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <string>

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
};

std::string paper_name(double width_mm, double height_mm) {
  const auto near = [](double a, double b) { return std::abs(a - b) < 0.5; };
  if (near(width_mm, 210) && near(height_mm, 297)) return " (A4 portrait)";
  if (near(width_mm, 297) && near(height_mm, 210)) return " (A4 landscape)";
  return " (larger than A4)";
}

int run_board(const BoardArgs& args) {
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
  return [args] { return run_board(*args); };
}

}  // namespace markerservo::cli
