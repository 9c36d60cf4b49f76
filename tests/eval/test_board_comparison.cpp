#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/eval/board_comparison.hpp"
#include "support/error_of.hpp"
#include "support/temp_dir.hpp"

namespace markerservo {
namespace {

using markerservo::test::error_of;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

/// The board through the configuration file and back: what a user would write for it.
BoardModel board_read_back(const BoardModel& board) {
  Config c = default_config();
  c.board = board;
  return parse_config(to_yaml(c), "derived board").board;
}

Config aruco_board_config() {
  static const std::filesystem::path file =
      std::filesystem::path(MARKERSERVO_SOURCE_DIR) / "config" / "aruco-board.yaml";
  return load_config(file);
}

TEST(BoardOfKind, AColourBoardBecomesArucoTagsAtTheSamePlaces) {
  const BoardModel colour = default_config().board;
  const BoardModel tags = board_of_kind(colour, BoardKind::aruco);
  EXPECT_EQ(tags.kind, BoardKind::aruco);
  EXPECT_EQ(tags.dictionary, ArucoDictionary::d4x4_50);
  EXPECT_EQ(tags.width, colour.width);
  EXPECT_EQ(tags.height, colour.height);
  EXPECT_EQ(tags.plate, colour.plate);
  EXPECT_EQ(tags.outer_size, colour.outer_size);
  EXPECT_DOUBLE_EQ(tags.inner_size, 0.04 * 4 / 6);  // 4x4 codes in a one-cell border
  EXPECT_EQ(tags.filter_size, 0);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(tags.markers[i].name, kMarkerNames[i]);
    EXPECT_EQ(tags.markers[i].id, static_cast<int>(i));
    EXPECT_EQ(tags.markers[i].position, colour.markers[i].position);
    EXPECT_TRUE(tags.markers[i].inner.empty());
  }
  // The shipped ArUco board is this very board, but for its name.
  BoardModel shipped = aruco_board_config().board;
  shipped.name = tags.name;
  EXPECT_EQ(board_read_back(tags), shipped);
}

TEST(BoardOfKind, AColourOrArucoBoardBecomesAprilTagsOfTag36h11) {
  const Config shipped_config =
      load_config(std::filesystem::path(MARKERSERVO_SOURCE_DIR) / "config" / "apriltag-board.yaml");
  for (const BoardModel& from : {default_config().board, aruco_board_config().board}) {
    const BoardModel april = board_of_kind(from, BoardKind::apriltag);
    EXPECT_EQ(april.kind, BoardKind::apriltag);
    EXPECT_EQ(april.family, AprilTagFamily::tag36h11);
    EXPECT_EQ(april.outer_size, from.outer_size);
    EXPECT_DOUBLE_EQ(april.inner_size, 0.04 * 6 / 8);  // 6 x 6 data cells in an 8-cell border
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(april.markers[i].id, static_cast<int>(i));
      EXPECT_EQ(april.markers[i].position, from.markers[i].position);
    }
    BoardModel shipped = shipped_config.board;
    shipped.name = april.name;
    EXPECT_EQ(board_read_back(april), shipped) << from.name;
  }
}

TEST(BoardOfKind, ATagBoardBecomesTheDefaultColourMarkersAtItsPlaces) {
  BoardModel tags = aruco_board_config().board;
  // Moved and larger tags: the colour markers follow them, their inner square at half the side.
  tags.outer_size = 0.05;
  tags.inner_size = tags.outer_size * 4 / 6;
  tags.markers[2].position = {0.07, 0.04};
  const BoardModel colour = board_of_kind(tags, BoardKind::colour);
  const BoardModel d = default_config().board;
  EXPECT_EQ(colour.kind, BoardKind::colour);
  EXPECT_EQ(colour.colours, d.colours);
  EXPECT_EQ(colour.outer_size, 0.05);
  EXPECT_DOUBLE_EQ(colour.inner_size, 0.025);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(colour.markers[i].inner, d.markers[i].inner);
    EXPECT_EQ(colour.markers[i].outer, d.markers[i].outer);
    EXPECT_EQ(colour.markers[i].id, -1);
    EXPECT_EQ(colour.markers[i].position, tags.markers[i].position);
  }
  EXPECT_EQ(board_read_back(colour), colour);
  // And back: the same tags, ids 0..3.
  BoardModel again = board_of_kind(colour, BoardKind::aruco);
  again.name = tags.name;
  EXPECT_EQ(again, tags);
}

TEST(BoardOfKind, ABoardOfTheKindIsKeptAsConfigured) {
  BoardModel b = default_config().board;
  b.markers[0].inner = "green";
  b.markers[1].inner = "red";
  EXPECT_EQ(board_of_kind(b, BoardKind::colour), b);
  const BoardModel tags = aruco_board_config().board;
  EXPECT_EQ(board_of_kind(tags, BoardKind::aruco), tags);
}

TEST(BoardOfKind, AFilterSquareIsDroppedAndTheTagsStayOnThePlate) {
  BoardModel filtered = default_config().board;
  filtered.filter_size = 0.05;
  for (MarkerSpec& m : filtered.markers) m.filter = "black";
  const BoardModel tags = board_of_kind(filtered, BoardKind::aruco);
  EXPECT_EQ(tags.filter_size, 0);
  EXPECT_EQ(tags.marker_extent(), filtered.outer_size);
  for (const MarkerSpec& m : tags.markers) EXPECT_FALSE(m.filter.has_value());
  EXPECT_EQ(board_read_back(tags).markers, tags.markers);
}

TEST(ParseBoardKinds, NamesInTheirOrder) {
  EXPECT_THAT(parse_board_kinds("colour,aruco"), ElementsAre(BoardKind::colour, BoardKind::aruco));
  EXPECT_THAT(parse_board_kinds("aruco,colour"), ElementsAre(BoardKind::aruco, BoardKind::colour));
  EXPECT_THAT(parse_board_kinds("aruco"), ElementsAre(BoardKind::aruco));
}

TEST(ParseBoardKinds, AnUnknownUnbuiltRepeatedOrEmptyKindIsAnErrorNamingIt) {
  EXPECT_EQ(error_of([] { static_cast<void>(parse_board_kinds("colour,arucoo")); }),
            "colour,arucoo: \"arucoo\" is not a board kind; must be one of colour, aruco, "
            "apriltag");
  EXPECT_EQ(comparable_kind_names(), "colour, aruco, apriltag");
  EXPECT_EQ(error_of([] { static_cast<void>(parse_board_kinds("aruco,colour,aruco")); }),
            "aruco,colour,aruco: board kind \"aruco\" is named twice");
  EXPECT_THAT(error_of([] { static_cast<void>(parse_board_kinds("colour,,aruco")); }),
              HasSubstr("colour,,aruco: an empty board kind"));
  for (const ComparableKind& k : kComparableKinds) {
    if (k.built) continue;
    const std::string name(enum_name(k.kind));
    EXPECT_EQ(error_of([&] { static_cast<void>(parse_board_kinds("colour," + name)); }),
              "colour," + name + ": board kind \"" + name +
                  "\" cannot be compared yet: this build does not render and detect it; the "
                  "kinds it compares are " +
                  comparable_kind_names());
  }
}

TEST(ParseBoardKinds, EveryKindHasAnEntryInTheTable) {
  for (const EnumName<BoardKind>& e : enum_names(BoardKind{})) {
    EXPECT_EQ(std::count_if(kComparableKinds.begin(), kComparableKinds.end(),
                            [&](const ComparableKind& c) { return c.kind == e.value; }),
              1)
        << e.name;
  }
}

TEST(MedianOf, MiddleValueOrMeanOfTheTwoMiddleOnes) {
  EXPECT_EQ(median_of({3, 1, 2}), 2);
  EXPECT_EQ(median_of({4, 1, 3, 2}), 2.5);
  EXPECT_TRUE(std::isnan(median_of({})));
}

TEST(CompareBoardKinds, AprilTagsDerivedFromTheColourBoardAreFoundOnTheCleanStillBoard) {
  ComparisonOptions options;
  options.input = "synth:still:clean:1";
  options.max_frames = 4;
  const std::vector<KindComparison> r =
      compare_board_kinds(default_config(), {BoardKind::apriltag}, options);
  ASSERT_EQ(r.size(), 1U);
  EXPECT_EQ(r[0].board.family, AprilTagFamily::tag36h11);
  EXPECT_EQ(r[0].detection.counts.detected, 4);
  EXPECT_EQ(r[0].detection.counts.wrong, 0);
  EXPECT_LT(r[0].detection.error.rms, 0.5);
  EXPECT_EQ(comparison_to_json(r)["kinds"][0]["family"], "tag36h11");
}

TEST(CompareBoardKinds, BothKindsFindTheCleanStillBoardAndTimeBothDetectors) {
  const Config c = default_config();
  ComparisonOptions options;
  options.input = "synth:still:clean:1";
  options.max_frames = 6;
  int calls = 0;
  const std::vector<KindComparison> r =
      compare_board_kinds(c, {BoardKind::aruco, BoardKind::colour}, options,
                          [&](std::size_t, int, std::optional<int> total) {
                            ++calls;
                            EXPECT_EQ(total, 6);
                          });
  EXPECT_EQ(calls, 12);
  ASSERT_EQ(r.size(), 2U);
  EXPECT_EQ(r[0].kind, BoardKind::aruco);
  EXPECT_EQ(r[0].board.kind, BoardKind::aruco);
  EXPECT_EQ(r[1].board, c.board);
  for (const KindComparison& k : r) {
    EXPECT_EQ(k.detection.counts.frames, 6);
    EXPECT_EQ(k.detection.counts.detected, 6) << enum_name(k.kind);
    EXPECT_EQ(k.detection.counts.wrong, 0);
    EXPECT_LT(k.detection.error.rms, 0.5) << enum_name(k.kind);
    EXPECT_EQ(k.times.tracking_ms.size(), 6U);
    EXPECT_EQ(k.times.full_frame_ms.size(), 6U);
    EXPECT_EQ(k.phases.size(), k.detection.phases.size());
    const std::vector<ComparisonRow> rows = comparison_rows(k);
    ASSERT_EQ(rows.size(), 1 + k.detection.phases.size());
    EXPECT_GT(rows[0].full_frame_ms, 0);
  }
  const std::string table = comparison_table(r);
  EXPECT_THAT(table, HasSubstr("| all | aruco | 6 | 100.0 % | 0 |"));
  EXPECT_THAT(table, HasSubstr("| all | colour | 6 | 100.0 % | 0 |"));
  const nlohmann::json j = comparison_to_json(r);
  ASSERT_EQ(j["kinds"].size(), 2U);
  EXPECT_EQ(j["kinds"][1]["kind"], "colour");
  EXPECT_EQ(j["kinds"][1]["all"]["detection_rate"], 1.0);

  const std::filesystem::path dir = test::temp_dir("compare_report");
  const std::vector<std::filesystem::path> files = write_comparison_report(r, dir, "still");
  // report.md, the plot of all frames and one per phase.
  ASSERT_EQ(files.size(), 2 + r[0].detection.phases.size());
  for (const auto& f : files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  std::filesystem::remove_all(dir);
}

TEST(CompareBoardKinds, FootageWithoutTruthIsRefused) {
  ComparisonOptions options;
  options.input = "clip.avi";
  EXPECT_EQ(
      error_of([&] {
        static_cast<void>(compare_board_kinds(default_config(), {BoardKind::colour}, options));
      }),
      "clip.avi: the comparison renders each board kind anew and needs "
      "synth:SCENARIO[:LIGHTING[:SEED]]");
}

}  // namespace
}  // namespace markerservo
