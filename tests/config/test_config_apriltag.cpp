#include <gtest/gtest.h>

#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/core/tag_codes.hpp"
#include "support/shipped_config.hpp"

namespace markerservo {
namespace {

std::string apriltag_text() { return test::shipped_config_text("apriltag-board.yaml"); }

/// config/apriltag-board.yaml with its first `from` replaced by `to`, read; the error's text,
/// or "" when it reads.
std::string apriltag_error(const std::string& from, const std::string& to) {
  return test::shipped_config_error("apriltag-board.yaml", from, to);
}

TEST(AprilTagConfig, TheExampleFileIsTheDefaultBoardsGeometryWithTags) {
  const Config c = load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/apriltag-board.yaml");
  const BoardModel& d = default_config().board;
  EXPECT_EQ(c.board.kind, BoardKind::apriltag);
  EXPECT_EQ(c.board.family, AprilTagFamily::tag36h11);
  EXPECT_TRUE(c.board.colours.empty());
  EXPECT_EQ(c.board.width, d.width);
  EXPECT_EQ(c.board.height, d.height);
  EXPECT_EQ(c.board.outer_size, d.outer_size);
  EXPECT_EQ(c.board.filter_size, 0.0);
  // tag36h11 as printed: the black border's 8 cells, the 6 x 6 code inside it.
  EXPECT_EQ(tag_cells_across(c.board), 8);
  EXPECT_DOUBLE_EQ(c.board.inner_size, d.outer_size * 6 / 8);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(c.board.markers[k].id, static_cast<int>(k));
    EXPECT_EQ(c.board.markers[k].position, d.markers[k].position);
  }
  EXPECT_EQ(parse_config(to_yaml(c), "round trip").board, c.board);
}

TEST(AprilTagConfig, TagStandard41h12IsItsNineCellsWithTheDataRingOutsideTheBorder) {
  const Config c = parse_config(
      [] {
        std::string t = apriltag_text();
        t.replace(t.find("family: tag36h11"), 16, "family: tagStandard41h12");
        return t;
      }(),
      "41h12.yaml");
  EXPECT_EQ(c.board.family, AprilTagFamily::tagStandard41h12);
  const cv::Mat cells = tag_cells(c.board, 0);
  ASSERT_EQ(cells.rows, 9);
  ASSERT_EQ(cells.cols, 9);
  // The black ring is the second ring of cells, the white square of five cells inside it;
  // the outer ring holds data cells of both colours.
  int outer_ink = 0;
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(cells.at<std::uint8_t>(1, i == 0 || i == 8 ? 1 : i), 0);
    EXPECT_EQ(cells.at<std::uint8_t>(7, i == 0 || i == 8 ? 7 : i), 0);
    if (i >= 2 && i <= 6) {
      EXPECT_EQ(cells.at<std::uint8_t>(2, i), 255);
      EXPECT_EQ(cells.at<std::uint8_t>(6, i), 255);
    }
    outer_ink += cells.at<std::uint8_t>(0, i) == 0 ? 1 : 0;
  }
  EXPECT_GT(outer_ink, 0);
  EXPECT_LT(outer_ink, 9);
  EXPECT_DOUBLE_EQ(c.board.inner_size, c.board.outer_size * 5 / 9);
  EXPECT_EQ(tag_code_count(c.board), 2115);
  EXPECT_EQ(parse_config(to_yaml(c), "round trip").board, c.board);
  // tag36h11 without its quiet zone: black all round.
  const cv::Mat t36 = tag_cells(
      load_config(std::string(MARKERSERVO_SOURCE_DIR) + "/config/apriltag-board.yaml").board, 5);
  ASSERT_EQ(t36.rows, 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(t36.at<std::uint8_t>(0, i), 0);
    EXPECT_EQ(t36.at<std::uint8_t>(7, i), 0);
    EXPECT_EQ(t36.at<std::uint8_t>(i, 0), 0);
    EXPECT_EQ(t36.at<std::uint8_t>(i, 7), 0);
  }
}

TEST(AprilTagConfig, ErrorsNameTheKey) {
  EXPECT_EQ(apriltag_error("family: tag36h11", "family: tag16h5"),
            "board.family = \"tag16h5\": must be one of tag36h11, tagStandard41h12");
  EXPECT_EQ(apriltag_error("family: tag36h11", "family: [tag36h11]"),
            "board.family = [tag36h11]: must be one of tag36h11, tagStandard41h12");
  EXPECT_EQ(apriltag_error("family: tag36h11", "dictionary: 4x4_50"),
            "board.dictionary = \"4x4_50\": needs board.kind = aruco");
  EXPECT_EQ(apriltag_error("kind: apriltag", "kind: aruco"),
            "board.family = \"tag36h11\": needs board.kind = apriltag");
  EXPECT_EQ(apriltag_error("id: 2}", "}"), "board.markers.C.id: missing; this key is required");
  EXPECT_EQ(apriltag_error("id: 2}", "id: 1}"),
            "board.markers.C.id = 1: board.markers.B.id is the same; each tag needs its own id");
  EXPECT_EQ(apriltag_error("id: 3}", "id: 587}"),
            "board.markers.D.id = 587: must be an integer in [0, 586]");
  EXPECT_EQ(apriltag_error("id: 3}", "id: -1}"),
            "board.markers.D.id = -1: must be an integer in [0, 586]");
  EXPECT_EQ(apriltag_error("id: 0}", "id: zero}"),
            "board.markers.A.id = \"zero\": must be an integer in [0, 586]");
  EXPECT_EQ(apriltag_error("id: 0}", "id: [0]}"),
            "board.markers.A.id = [0]: must be an integer in [0, 586]");
  // tagStandard41h12 has more codes.
  EXPECT_EQ(apriltag_error("id: 3}", "id: 2114}"),
            "board.markers.D.id = 2114: must be an integer in [0, 586]");
  EXPECT_EQ(apriltag_error("family: tag36h11", "family: tagStandard41h12"), "");
  EXPECT_EQ(apriltag_error("outer_size: 0.04", "outer_size: 0.04\n  inner_size: 0.02"),
            "board.inner_size = 0.02: not used by an apriltag board (board.outer_size is the "
            "tag's side)");
  EXPECT_EQ(apriltag_error("outer_size: 0.04", "outer_size: big"),
            "board.outer_size = \"big\": must be a number in (0, 1]");
  EXPECT_EQ(apriltag_error("id: 0}", "id: 0, inner: red}"),
            "board.markers.A.inner: unknown key; allowed keys are position, id");
  EXPECT_EQ(apriltag_error("position: [-0.075, -0.044]", "position: [-0.2, -0.044]"),
            "board.markers.A.position = [-0.2, -0.044]: the marker must lie on the plate "
            "(board.width x board.height)");
  EXPECT_EQ(apriltag_error("kind: apriltag", "kind: colour"),
            "colours: give `colours` and `board` together (the board names colours)");
}

}  // namespace
}  // namespace markerservo
