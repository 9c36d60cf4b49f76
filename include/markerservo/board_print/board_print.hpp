#pragma once

#include <filesystem>

#include "markerservo/core/board.hpp"
#include "markerservo/core/camera_calibration.hpp"

namespace markerservo {

/// How a board is laid out on paper.
struct BoardPrintOptions {
  double dpi = 300.0;           ///< raster resolution of the PNG [dots per inch]
  double scale_bar_mm = 100.0;  ///< length of the printed scale bar [mm]
};

/// The page the board is printed on, width and height [mm]: A4 portrait or landscape when
/// the board, its scale bar and notes fit, otherwise the board's size plus margins.
[[nodiscard]] Eigen::Vector2d board_page_size_mm(const BoardModel& board,
                                                 const BoardPrintOptions& options = {});

/// Writes the board at true scale as a PNG whose pHYs chunk carries `dpi`, with the plate
/// outline, every marker, the marker names, a scale bar and a note to print at 100 %.
/// Throws Error naming the key for options out of range ("dpi = 20: must be a number in
/// [50, 2400]") and Failure beginning with the path when the file cannot be written.
void write_board_png(const BoardModel& board, const std::filesystem::path& path,
                     const BoardPrintOptions& options = {});

/// Writes the same page as a vector PDF at true scale (1 pt = 1/72 inch).
void write_board_pdf(const BoardModel& board, const std::filesystem::path& path,
                     const BoardPrintOptions& options = {});

/// The page a calibration target is printed on, width and height [mm], chosen as for the board.
[[nodiscard]] Eigen::Vector2d target_page_size_mm(const CalibrationTarget& target,
                                                  const BoardPrintOptions& options = {});

/// Writes a calibration target at true scale as a PNG (pHYs carries `dpi`): a chessboard of
/// (columns + 1) x (rows + 1) squares, or its grid of dots (dot_diameter), on a white sheet
/// with a margin of 1.5 spacings around its points, the cut line, a scale bar and a note
/// naming the calibrate-camera options that find it. Errors as write_board_png; Error naming
/// the key for a bad target (check_target).
void write_target_png(const CalibrationTarget& target, const std::filesystem::path& path,
                      const BoardPrintOptions& options = {});

/// Writes the same page as a vector PDF at true scale.
void write_target_pdf(const CalibrationTarget& target, const std::filesystem::path& path,
                      const BoardPrintOptions& options = {});

}  // namespace markerservo
