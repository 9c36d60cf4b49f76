#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "markerservo/core/apriltag_family.hpp"
#include "markerservo/core/aruco_dictionary.hpp"
#include "markerservo/core/colour.hpp"
#include "markerservo/core/enum_names.hpp"

namespace markerservo {

/// The four marker names, in the board's order: A top-left, B top-right, C bottom-right,
/// D bottom-left, as the camera sees the upright board.
inline constexpr std::array<char, 4> kMarkerNames{'A', 'B', 'C', 'D'};

/// What the board's markers are: colour squares (an inner square in an outer one), ArUco tags
/// (each a code of the board's dictionary) or AprilTags (each a code of the board's family),
/// a tag told apart by its id.
enum class BoardKind { colour, aruco, apriltag };

constexpr std::array<EnumName<BoardKind>, 3> enum_names(BoardKind) {
  return {{{BoardKind::colour, "colour"},
           {BoardKind::aruco, "aruco"},
           {BoardKind::apriltag, "apriltag"}}};
}
static_assert(enum_names_valid<BoardKind>());

/// Whether the board's markers are tags (aruco, apriltag), found by their codes, not colours.
[[nodiscard]] constexpr bool is_tag_board(BoardKind kind) { return kind != BoardKind::colour; }

/// One square marker on the board: an inner square of one colour centred in an outer
/// square of another, optionally inside a third "filter" square shared by all markers.
struct MarkerSpec {
  char name = 'A';                    ///< 'A'..'D'
  Eigen::Vector2d position;           ///< centre in the board frame [m]
  std::string inner;                  ///< colour name of the inner square
  std::string outer;                  ///< colour name of the outer square
  std::optional<std::string> filter;  ///< colour name of the optional third, outermost square
  int id =
      -1;  ///< tag boards: the tag's id in the board's dictionary or family; -1 on colour boards
  bool operator==(const MarkerSpec&) const = default;
};

/// The hand-held board. Board frame: origin at the board centre, x from A to B, y from A to
/// D, z = x cross y (away from the camera for a board facing it); metres.
struct BoardModel {
  std::string name = "default";
  BoardKind kind =
      BoardKind::colour;  ///< colour: inner/outer/filter squares; aruco, apriltag: tags
  ArucoDictionary dictionary = ArucoDictionary::d4x4_50;  ///< aruco boards: the tags' codes
  AprilTagFamily family = AprilTagFamily::tag36h11;       ///< apriltag boards: the tags' codes
  double width = 0.21;                                    ///< plate width along x [m]
  double height = 0.148;                                  ///< plate height along y [m]
  Rgb plate{245, 245, 240};                               ///< printed colour of the plate
  double inner_size = 0.02;  ///< side of each inner square [m]; tags: of the code inside the
                             ///< tag's black border (derived, not configured; tag_cells)
  double outer_size = 0.04;  ///< side of each outer square [m]; tags: of the tag as printed
                             ///< (tag_cells: aruco border included, apriltag without quiet zone)
  double filter_size = 0.0;  ///< side of the filter squares [m]; 0 when markers have none
  std::array<MarkerSpec, 4> markers;  ///< A, B, C, D in that order
  std::vector<Colour> colours;        ///< every colour the markers name (tags: may be empty)
  bool operator==(const BoardModel&) const = default;

  /// The colour named `name`. Precondition: it is one of `colours` (validated on load).
  [[nodiscard]] const Colour& colour(const std::string& colour_name) const;

  /// Marker centres as 3-D points in the board frame (z = 0) [m], A..D.
  [[nodiscard]] std::array<Eigen::Vector3d, 4> marker_points() const;

  /// Side of the largest square of a marker (filter if present, else outer) [m].
  [[nodiscard]] double marker_extent() const { return filter_size > 0 ? filter_size : outer_size; }
};

}  // namespace markerservo
