#include <gtest/gtest.h>

#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "support/shipped_config.hpp"

namespace markerservo {
namespace {

/// config/aruco-board.yaml with its first `from` replaced by `to`, read; the error's text,
/// or "" when it reads.
std::string aruco_error(const std::string& from, const std::string& to) {
  return test::shipped_config_error("aruco-board.yaml", from, to);
}

TEST(ArucoConfig, TheExampleFileIsTheDefaultBoardsGeometryWithTags) {
  const Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/aruco-board.yaml");
  const BoardModel& d = default_config().board;
  EXPECT_EQ(c.board.kind, BoardKind::aruco);
  EXPECT_EQ(d.kind, BoardKind::colour);
  EXPECT_EQ(c.board.dictionary, ArucoDictionary::d4x4_50);
  EXPECT_TRUE(c.board.colours.empty());
  EXPECT_EQ(c.board.width, d.width);
  EXPECT_EQ(c.board.height, d.height);
  EXPECT_EQ(c.board.outer_size, d.outer_size);
  EXPECT_EQ(c.board.filter_size, 0.0);
  // The code inside the black border: 4 of 6 cells across.
  EXPECT_DOUBLE_EQ(c.board.inner_size, d.outer_size * 4 / 6);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(c.board.markers[k].id, static_cast<int>(k));
    EXPECT_EQ(c.board.markers[k].position, d.markers[k].position);
    EXPECT_EQ(d.markers[k].id, -1);
  }
  // Written out and read back, it is the same board (and the colour boards stay as they were).
  EXPECT_EQ(parse_config(to_yaml(c), "round trip").board, c.board);
  EXPECT_EQ(to_yaml(default_config()).find("kind:"), std::string::npos);
}

TEST(ArucoConfig, ErrorsNameTheKey) {
  EXPECT_EQ(aruco_error("kind: aruco", "kind: fiducial"),
            "board.kind = \"fiducial\": must be one of colour, aruco, apriltag");
  EXPECT_EQ(aruco_error("kind: aruco", "kind: apriltag"),
            "board.dictionary = \"4x4_50\": needs board.kind = aruco");
  EXPECT_EQ(aruco_error("dictionary: 4x4_50", "dictionary: 4x4_51"),
            "board.dictionary = \"4x4_51\": must be one of 4x4_50, 4x4_100, 4x4_250, 4x4_1000, "
            "5x5_50, 5x5_100, 5x5_250, 5x5_1000, 6x6_50, 6x6_100, 6x6_250, 6x6_1000, 7x7_50, "
            "7x7_100, 7x7_250, 7x7_1000, aruco_original, apriltag_16h5, apriltag_25h9, "
            "apriltag_36h10, apriltag_36h11");
  EXPECT_EQ(aruco_error("id: 2}", "}"), "board.markers.C.id: missing; this key is required");
  EXPECT_EQ(aruco_error("id: 2}", "id: 1}"),
            "board.markers.C.id = 1: board.markers.B.id is the same; each tag needs its own id");
  EXPECT_EQ(aruco_error("id: 3}", "id: 50}"),
            "board.markers.D.id = 50: must be an integer in [0, 49]");
  EXPECT_EQ(aruco_error("id: 3}", "id: -1}"),
            "board.markers.D.id = -1: must be an integer in [0, 49]");
  EXPECT_EQ(aruco_error("id: 0}", "id: zero}"),
            "board.markers.A.id = \"zero\": must be an integer in [0, 49]");
  // A larger dictionary has more ids.
  EXPECT_EQ(aruco_error("4x4_50", "4x4_100\n  # "), "");
  EXPECT_EQ(aruco_error("id: 3}", "id: 99}").find("board.markers.D.id"), 0u);
  EXPECT_EQ(aruco_error("outer_size: 0.04", "inner_size: 0.02"),
            "board.inner_size = 0.02: not used by an aruco board (board.outer_size is the tag's "
            "side)");
  EXPECT_EQ(aruco_error("id: 0}", "id: 0, inner: red}"),
            "board.markers.A.inner: unknown key; allowed keys are position, id");
  EXPECT_EQ(aruco_error("position: [-0.075, -0.044]", "position: [-0.2, -0.044]"),
            "board.markers.A.position = [-0.2, -0.044]: the marker must lie on the plate "
            "(board.width x board.height)");
  // A colour board names colours: without them the missing key is `colours`.
  EXPECT_EQ(aruco_error("kind: aruco", "kind: colour"),
            "colours: give `colours` and `board` together (the board names colours)");
}

}  // namespace
}  // namespace markerservo
