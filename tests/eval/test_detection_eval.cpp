#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/detection_csv.hpp"
#include "markerservo/eval/detection_eval.hpp"

namespace markerservo {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Truth of n frames: the board drifting right, all markers fully visible; phase "x" for the
// first half and "y" for the rest.
std::vector<FrameTruth> make_truth(int n) {
  std::vector<FrameTruth> truth;
  for (int i = 0; i < n; ++i) {
    FrameTruth f;
    f.frame = i;
    f.time = i / 30.0;
    f.phase.assign(1, i < n / 2 ? 'x' : 'y');  // (GCC 12 warns falsely on a char* assignment)
    const Eigen::Vector2d shift(0.7 * i, 0.1 * i);
    const std::array<Eigen::Vector2d, 4> uv{Eigen::Vector2d(200, 150), Eigen::Vector2d(440, 150),
                                            Eigen::Vector2d(440, 330), Eigen::Vector2d(200, 330)};
    for (std::size_t k = 0; k < 4; ++k) f.markers[k] = {uv[k] + shift, 1.0};
    truth.push_back(f);
  }
  return truth;
}

std::vector<Detection> perfect(const std::vector<FrameTruth>& truth) {
  std::vector<Detection> detections(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      detections[i].markers[k] = {MarkerStatus::found, truth[i].markers[k].uv, 30.0};
    }
  }
  return detections;
}

TEST(EvaluateDetections, PerfectDetectionsScoreFully) {
  const std::vector<FrameTruth> truth = make_truth(30);
  const DetectionReport r = evaluate_detections(perfect(truth), truth);
  EXPECT_EQ(r.counts.frames, 30);
  EXPECT_EQ(r.counts.detected, 30);
  EXPECT_DOUBLE_EQ(r.counts.detection_rate(), 1.0);
  EXPECT_DOUBLE_EQ(r.counts.error_free_rate(), 1.0);
  EXPECT_EQ(
      r.counts.one_missed + r.counts.two_or_more_missed + r.counts.wrong + r.counts.with_error, 0);
  EXPECT_EQ(r.error.count, 120);
  EXPECT_DOUBLE_EQ(r.error.rms, 0.0);
  EXPECT_DOUBLE_EQ(r.error.max, 0.0);
  for (const MarkerSummary& m : r.markers) {
    EXPECT_EQ(m.visible, 30);
    EXPECT_EQ(m.accurate, 30);
    EXPECT_EQ(m.error.count, 30);
  }
  ASSERT_EQ(r.frames.size(), 30u);
  EXPECT_EQ(r.frames[7].visible, 4);
  EXPECT_TRUE(r.frames[7].detected);
}

TEST(EvaluateDetections, TwoPixelsOffIsFoundButNotAccurate) {
  const std::vector<FrameTruth> truth = make_truth(20);
  std::vector<Detection> d = perfect(truth);
  d[3].markers[1].uv += Eigen::Vector2d(2.0, 0.0);
  const DetectionReport r = evaluate_detections(d, truth);
  EXPECT_EQ(r.frames[3].markers[1].outcome, MarkerOutcome::inaccurate);
  EXPECT_FALSE(r.frames[3].detected);
  EXPECT_FALSE(r.frames[3].wrong);
  EXPECT_EQ(r.frames[3].missed, 0);
  EXPECT_EQ(r.counts.detected, 19);
  EXPECT_EQ(r.counts.with_error, 0);  // neither missed nor wrong: only inaccurate
  EXPECT_EQ(r.markers[1].inaccurate, 1);
  EXPECT_NEAR(r.error.max, 2.0, 1e-12);
  EXPECT_NEAR(r.error.rms, std::sqrt(4.0 / 80), 1e-12);
  EXPECT_NEAR(r.markers[1].error.max, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.markers[0].error.max, 0.0);
  // Within 1.5 px it is accurate.
  d[3].markers[1].uv = truth[3].markers[1].uv + Eigen::Vector2d(0.9, 1.2);
  EXPECT_EQ(evaluate_detections(d, truth).frames[3].markers[1].outcome, MarkerOutcome::accurate);
}

TEST(EvaluateDetections, SwappedIdentityIsAWrongDetection) {
  const std::vector<FrameTruth> truth = make_truth(10);
  std::vector<Detection> d = perfect(truth);
  std::swap(d[5].markers[0].uv, d[5].markers[1].uv);
  const DetectionReport r = evaluate_detections(d, truth);
  EXPECT_EQ(r.frames[5].markers[0].outcome, MarkerOutcome::wrong);
  EXPECT_EQ(r.frames[5].markers[1].outcome, MarkerOutcome::wrong);
  EXPECT_TRUE(r.frames[5].wrong);
  EXPECT_FALSE(r.frames[5].detected);
  EXPECT_EQ(r.counts.wrong, 1);
  EXPECT_EQ(r.counts.with_error, 1);
  EXPECT_EQ(r.markers[0].wrong, 1);
  EXPECT_EQ(r.markers[1].wrong, 1);
  // Wrong detections are counted apart, not folded into the centre error.
  EXPECT_EQ(r.error.count, 38);
  EXPECT_DOUBLE_EQ(r.error.max, 0.0);
}

TEST(EvaluateDetections, WrongThresholdIsTenPixelsOrHalfTheNeighbourDistance) {
  std::vector<FrameTruth> truth = make_truth(1);
  std::vector<Detection> d = perfect(truth);
  d[0].markers[2].uv += Eigen::Vector2d(9.5, 0);
  EXPECT_EQ(evaluate_detections(d, truth).frames[0].markers[2].outcome, MarkerOutcome::inaccurate);
  d[0].markers[2].uv += Eigen::Vector2d(1.0, 0);
  EXPECT_EQ(evaluate_detections(d, truth).frames[0].markers[2].outcome, MarkerOutcome::wrong);
  // A far board: D only 12 px from C, so 7 px off is past half the distance.
  truth[0].markers[3].uv = truth[0].markers[2].uv + Eigen::Vector2d(-12, 0);
  d = perfect(truth);
  d[0].markers[3].uv += Eigen::Vector2d(0, 7);
  EXPECT_EQ(evaluate_detections(d, truth).frames[0].markers[3].outcome, MarkerOutcome::wrong);
  d[0].markers[3].uv = truth[0].markers[3].uv + Eigen::Vector2d(0, 5);
  EXPECT_EQ(evaluate_detections(d, truth).frames[0].markers[3].outcome, MarkerOutcome::inaccurate);
  // A custom threshold.
  EvalOptions o;
  o.wrong_px = 4;
  EXPECT_EQ(evaluate_detections(d, truth, o).frames[0].markers[3].outcome, MarkerOutcome::wrong);
  // A NaN centre can never be right.
  d[0].markers[3].uv.x() = std::nan("");
  EXPECT_EQ(evaluate_detections(d, truth).frames[0].markers[3].outcome, MarkerOutcome::wrong);
}

TEST(EvaluateDetections, FoundWhereNotInViewIsWrongButPartlyVisibleIsNot) {
  std::vector<FrameTruth> truth = make_truth(2);
  truth[0].markers[3].visibility = 0.0;  // e.g. outside the image or covered by the hand
  truth[1].markers[3].visibility = 0.3;
  const DetectionReport r = evaluate_detections(perfect(truth), truth);
  EXPECT_EQ(r.frames[0].markers[3].outcome, MarkerOutcome::wrong);
  EXPECT_TRUE(r.frames[0].wrong);
  EXPECT_EQ(r.frames[1].markers[3].outcome, MarkerOutcome::accurate);
  EXPECT_FALSE(r.frames[1].wrong);
  EXPECT_TRUE(r.frames[1].detected);
  EXPECT_EQ(r.frames[1].visible, 3);
  // Neither enters the centre error: one is wrong, the other not visible enough.
  EXPECT_EQ(r.error.count, 6);
}

TEST(EvaluateDetections, CountsOneAndTwoOrMoreMissed) {
  const std::vector<FrameTruth> truth = make_truth(10);
  std::vector<Detection> d = perfect(truth);
  d[1].markers[2].status = MarkerStatus::missing;
  d[4].markers[0].status = MarkerStatus::predicted;  // predicted is not found
  d[6].markers[1].status = MarkerStatus::missing;
  d[6].markers[3].status = MarkerStatus::missing;
  d[8] = Detection{};  // nothing at all
  const DetectionReport r = evaluate_detections(d, truth);
  EXPECT_EQ(r.counts.one_missed, 2);
  EXPECT_EQ(r.counts.two_or_more_missed, 2);
  EXPECT_EQ(r.counts.wrong, 0);
  EXPECT_EQ(r.counts.with_error, 4);
  EXPECT_EQ(r.counts.detected, 6);
  EXPECT_DOUBLE_EQ(r.counts.detection_rate(), 0.6);
  EXPECT_EQ(r.frames[8].missed, 4);
  EXPECT_EQ(r.frames[4].markers[0].outcome, MarkerOutcome::missed);
  EXPECT_EQ(r.markers[0].predicted, 1);
  EXPECT_EQ(r.markers[0].missed, 2);
  EXPECT_EQ(r.markers[0].found, 8);
  EXPECT_EQ(r.error.count, 40 - 8);
}

TEST(EvaluateDetections, HalfVisibleMarkerNotFoundIsNotMissed) {
  std::vector<FrameTruth> truth = make_truth(4);
  truth[2].markers[1].visibility = 0.5;
  std::vector<Detection> d = perfect(truth);
  d[2].markers[1].status = MarkerStatus::missing;
  const DetectionReport r = evaluate_detections(d, truth);
  EXPECT_EQ(r.frames[2].markers[1].outcome, MarkerOutcome::hidden);
  EXPECT_EQ(r.frames[2].missed, 0);
  EXPECT_TRUE(r.frames[2].detected);
  EXPECT_EQ(r.counts.one_missed, 0);
  EXPECT_EQ(r.markers[1].visible, 3);
  // At the visibility threshold it counts.
  truth[2].markers[1].visibility = kVisibleFraction;
  EXPECT_EQ(evaluate_detections(d, truth).counts.one_missed, 1);
}

TEST(EvaluateDetections, ErrorStatisticsAreExact) {
  // Errors of 0, 1, ..., 19 px on marker A, with wrong_px raised so that all of them count.
  const std::vector<FrameTruth> truth = make_truth(20);
  std::vector<Detection> d = perfect(truth);
  for (std::size_t i = 0; i < 20; ++i) d[i].markers[0].uv.y() += static_cast<double>(i);
  EvalOptions o;
  o.wrong_px = 50;
  const DetectionReport r = evaluate_detections(d, truth, o);
  const ErrorStats& a = r.markers[0].error;
  EXPECT_EQ(a.count, 20);
  EXPECT_NEAR(a.median, 9.5, 1e-12);
  EXPECT_NEAR(a.p95, 18.05, 1e-12);  // 0.95 * 19 between ranks 18 and 19
  EXPECT_NEAR(a.max, 19.0, 1e-12);
  EXPECT_NEAR(a.rms, std::sqrt(2470.0 / 20), 1e-12);  // sum of i^2 for i < 20 is 2470
  EXPECT_NEAR(r.error.rms, std::sqrt(2470.0 / 80), 1e-12);
  EXPECT_EQ(r.markers[0].accurate, 2);  // 0 and 1 px
}

TEST(EvaluateDetections, SummarisesPerPhaseInOrder) {
  const std::vector<FrameTruth> truth = make_truth(10);  // x: 0..4, y: 5..9
  std::vector<Detection> d = perfect(truth);
  d[7].markers[2].status = MarkerStatus::missing;
  d[8].markers[0].uv += Eigen::Vector2d(3, 4);
  const DetectionReport r = evaluate_detections(d, truth);
  ASSERT_EQ(r.phases.size(), 2u);
  EXPECT_EQ(r.phases[0].phase, "x");
  EXPECT_EQ(r.phases[0].counts.frames, 5);
  EXPECT_EQ(r.phases[0].counts.detected, 5);
  EXPECT_DOUBLE_EQ(r.phases[0].error.max, 0.0);
  EXPECT_EQ(r.phases[1].phase, "y");
  EXPECT_EQ(r.phases[1].counts.frames, 5);
  EXPECT_EQ(r.phases[1].counts.one_missed, 1);
  EXPECT_EQ(r.phases[1].counts.detected, 3);
  EXPECT_NEAR(r.phases[1].error.max, 5.0, 1e-12);
  EXPECT_EQ(r.phases[1].error.count, 19);
}

TEST(EvaluateDetections, SizeMismatchAndBadOptionsAreErrors) {
  const std::vector<FrameTruth> truth = make_truth(5);
  std::vector<Detection> d = perfect(truth);
  d.pop_back();
  try {
    (void)evaluate_detections(d, truth);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "detections have 4 frames, the truth 5: they must be the same frames, one "
                 "detection per truth row");
  }
  EvalOptions o;
  o.accurate_px = 0;
  EXPECT_THROW(
      {
        try {
          (void)evaluate_detections(perfect(truth), truth, o);
        } catch (const Error& e) {
          EXPECT_STREQ(e.what(), "accurate_px = 0: must be in (0, 1000) px");
          throw;
        }
      },
      Error);
  o = {};
  o.wrong_px = 1;
  EXPECT_THROW((void)evaluate_detections(perfect(truth), truth, o), Error);
}

TEST(EvaluateDetections, EmptyInputGivesAnEmptyReport) {
  const DetectionReport r = evaluate_detections({}, {});
  EXPECT_EQ(r.counts.frames, 0);
  EXPECT_DOUBLE_EQ(r.counts.detection_rate(), 1.0);
  EXPECT_EQ(r.error.count, 0);
  EXPECT_TRUE(r.phases.empty());
}

TEST(SummaryTable, ShowsThisRunBesideTheThesis) {
  const std::vector<FrameTruth> truth = make_truth(10);
  std::vector<Detection> d = perfect(truth);
  d[2].markers[2].status = MarkerStatus::missing;
  const std::string table = summary_table(evaluate_detections(d, truth));
  EXPECT_THAT(table,
              HasSubstr("| | this run | thesis, morning | thesis, afternoon | thesis, evening |"));
  EXPECT_THAT(table, HasSubstr("| frames | 10 | 616 | 574 | 750 |"));
  EXPECT_THAT(
      table,
      HasSubstr("| one marker missed | 1 (10.0 %) | 25 (4.1 %) | 17 (3.0 %) | 22 (2.9 %) |"));
  EXPECT_THAT(
      table,
      HasSubstr("| two or more missed | 0 (0.0 %) | 35 (5.7 %) | 20 (3.5 %) | 23 (3.1 %) |"));
  EXPECT_THAT(table,
              HasSubstr("| wrong detection | 0 (0.0 %) | 0 (0.0 %) | 0 (0.0 %) | 3 (0.4 %) |"));
  EXPECT_THAT(table, HasSubstr("| frames without error | 90.0 % | 90.3 % | 93.6 % | 93.6 % |"));
  EXPECT_THAT(table, HasSubstr("| all visible found within 1.5 px | 90.0 % | - | - | - |"));
}

TEST(ReportJson, HasTheFigures) {
  const std::vector<FrameTruth> truth = make_truth(6);
  std::vector<Detection> d = perfect(truth);
  d[1].markers[3].status = MarkerStatus::missing;
  const nlohmann::json j = report_to_json(evaluate_detections(d, truth));
  EXPECT_EQ(j.at("frames"), 6);
  EXPECT_EQ(j.at("one_missed"), 1);
  EXPECT_EQ(j.at("two_or_more_missed"), 0);
  EXPECT_EQ(j.at("wrong"), 0);
  EXPECT_EQ(j.at("with_error"), 1);
  EXPECT_EQ(j.at("detected"), 5);
  EXPECT_NEAR(j.at("detection_rate").get<double>(), 5.0 / 6, 1e-12);
  EXPECT_NEAR(j.at("error_free_rate").get<double>(), 5.0 / 6, 1e-12);
  EXPECT_EQ(j.at("error_px").at("count"), 23);
  for (const char* key : {"rms", "median", "p95", "max"})
    EXPECT_TRUE(j.at("error_px").contains(key)) << key;
  EXPECT_EQ(j.at("options").at("accurate_px"), 1.5);
  EXPECT_EQ(j.at("markers").at("D").at("missed"), 1);
  EXPECT_EQ(j.at("markers").at("A").at("error_px").at("count"), 6);
  ASSERT_EQ(j.at("phases").size(), 2u);
  EXPECT_EQ(j.at("phases")[0].at("phase"), "x");
  ASSERT_EQ(j.at("timeline").size(), 6u);
  EXPECT_EQ(j.at("timeline")[1].at("missed"), 1);
  EXPECT_TRUE(j.at("timeline")[1].at("error_px")[3].is_null());
  EXPECT_EQ(j.at("timeline")[1].at("error_px")[0], 0.0);
  ASSERT_EQ(j.at("thesis").size(), 3u);
  EXPECT_EQ(j.at("thesis")[2].at("wrong"), 3);
  // It survives a round trip through text.
  EXPECT_EQ(nlohmann::json::parse(j.dump()), j);
}

fs::path temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / fmt::format("markerservo_eval_{}_{}", ::getpid(), name);
  fs::remove_all(p);
  return p;
}

TEST(DetectionReportFiles, WritesMarkdownAndPlots) {
  std::vector<FrameTruth> truth = make_truth(40);
  std::vector<Detection> d = perfect(truth);
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      d[i].markers[k].uv +=
          Eigen::Vector2d(0.05 * static_cast<double>(k + 1), 0.02 * static_cast<double>(i % 7));
    }
  }
  d[10].markers[1].status = MarkerStatus::missing;
  d[11].markers[1].status = MarkerStatus::predicted;
  d[11].markers[2].status = MarkerStatus::missing;
  std::swap(d[30].markers[0].uv, d[30].markers[3].uv);
  truth[20].markers[3].visibility = 0.2;
  d[20].markers[3].status = MarkerStatus::predicted;
  const DetectionReport r = evaluate_detections(d, truth);

  const fs::path dir = temp_dir("report") / "nested";
  const std::vector<fs::path> files = write_detection_report(r, dir, "Test run {with braces}");
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0], dir / "report.md");
  EXPECT_EQ(files[1], dir / "error_timeline.png");
  EXPECT_EQ(files[2], dir / "found_strip.png");

  std::ifstream md(dir / "report.md");
  std::stringstream text;
  text << md.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("# Test run {with braces}\n"));
  EXPECT_THAT(text.str(), HasSubstr("| frames | 40 | 616 | 574 | 750 |"));
  EXPECT_THAT(text.str(), HasSubstr("## Per marker"));
  EXPECT_THAT(text.str(), HasSubstr("| B | 40 | 38 | 1 | "));
  EXPECT_THAT(text.str(), HasSubstr("## Per phase"));
  EXPECT_THAT(text.str(), HasSubstr("| x | 20 | 1 | 1 | 0 | 90.0 % |"));
  EXPECT_THAT(text.str(), HasSubstr("![Centre error per marker and frame](error_timeline.png)"));
  EXPECT_THAT(text.str(), HasSubstr("![Outcome per marker and frame](found_strip.png)"));

  const cv::Mat timeline = cv::imread((dir / "error_timeline.png").string());
  EXPECT_EQ(timeline.cols, kReportPlotWidth);
  EXPECT_EQ(timeline.rows, kTimelinePlotHeight);
  const cv::Mat strip = cv::imread((dir / "found_strip.png").string());
  EXPECT_EQ(strip.cols, kReportPlotWidth);
  EXPECT_EQ(strip.rows, kStripPlotHeight);
  EXPECT_GT(fs::file_size(dir / "error_timeline.png"), 10000u);
  EXPECT_GT(fs::file_size(dir / "found_strip.png"), 5000u);
  // The strip is mostly the "found" green, with the red of the missed frames.
  cv::Mat green;
  cv::inRange(strip, cv::Scalar(50, 160, 30), cv::Scalar(80, 200, 70), green);
  EXPECT_GT(cv::countNonZero(green), strip.total() / 4);
  cv::Mat red;
  cv::inRange(strip, cv::Scalar(0, 0, 200), cv::Scalar(50, 50, 255), red);
  EXPECT_GT(cv::countNonZero(red), 100);
  fs::remove_all(dir.parent_path());
}

TEST(DetectionReportFiles, UnwritableFolderIsAnError) {
  const fs::path file = temp_dir("blocker");
  std::ofstream(file) << "a file where the folder should go";
  const std::vector<FrameTruth> truth = make_truth(3);
  EXPECT_THROW(
      {
        try {
          (void)write_detection_report(evaluate_detections(perfect(truth), truth), file / "sub",
                                       "t");
        } catch (const Error& e) {
          EXPECT_THAT(e.what(),
                      StartsWith((file / "sub").string() + ": cannot create this folder"));
          EXPECT_EQ(e.kind(), ErrorKind::failure);
          throw;
        }
      },
      Error);
  fs::remove(file);
}

TEST(DetectionCsv, RoundTrips) {
  const std::vector<FrameTruth> truth = make_truth(5);
  std::vector<Detection> d = perfect(truth);
  d[1].markers[2] = {MarkerStatus::missing, {0, 0}, 0};
  d[3].markers[0] = {MarkerStatus::predicted, {12.25, -3.5}, 0};
  const fs::path dir = temp_dir("csv");
  fs::create_directories(dir);
  write_detection_csv(dir / "d.csv", d);

  std::ifstream in(dir / "d.csv");
  std::string header;
  std::string row;
  std::getline(in, header);
  EXPECT_EQ(header, "frame,marker,found,u,v,status,size_px");
  std::getline(in, row);
  EXPECT_EQ(row, "0,A,1,200.0000,150.0000,found,30.000");
  std::vector<std::string> rows;
  while (std::getline(in, row)) rows.push_back(row);
  EXPECT_EQ(rows.size(), 19u);
  EXPECT_EQ(rows[5], "1,C,0,,,missing,");
  EXPECT_EQ(rows[11], "3,A,0,12.2500,-3.5000,predicted,");

  const std::vector<Detection> back = read_detection_csv(dir / "d.csv");
  ASSERT_EQ(back.size(), d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(back[i].markers[k].status, d[i].markers[k].status) << i << k;
      if (d[i].markers[k].status != MarkerStatus::missing) {
        EXPECT_NEAR((back[i].markers[k].uv - d[i].markers[k].uv).norm(), 0, 1e-4) << i << k;
      }
      EXPECT_NEAR(back[i].markers[k].size_px, d[i].markers[k].size_px, 1e-3);
    }
  }
  fs::remove_all(dir);
}

std::string csv_error(const std::string& text) {
  const fs::path dir = temp_dir("bad_csv");
  fs::create_directories(dir);
  const fs::path path = dir / "bad.csv";
  std::ofstream(path) << text;
  std::string message = "no error";
  try {
    (void)read_detection_csv(path);
  } catch (const Error& e) {
    message = e.what();
    const std::string prefix = path.string() + ": ";
    if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
  }
  fs::remove_all(dir);
  return message;
}

TEST(DetectionCsv, BadInputNamesLineAndColumn) {
  const std::string header = "frame,marker,found,u,v,status,size_px\n";
  const std::string frame0 =
      "0,A,1,1,2,found,3\n0,B,1,1,2,found,3\n0,C,1,1,2,found,3\n0,D,0,,,missing,\n";
  EXPECT_EQ(csv_error("frame,marker,u,v\n"),
            "line 1 has no column \"found\"; a detection CSV needs frame,marker,found,u,v");
  EXPECT_EQ(csv_error(header + "0,A,1,abc,2,found,3\n"),
            "line 2, column 4 (u) = \"abc\": not a finite number");
  EXPECT_EQ(csv_error(header + "0,E,1,1,2,found,3\n"),
            "line 2, column 2 (marker) = \"E\": must be A, B, C or D");
  EXPECT_EQ(csv_error(header + "0,A,yes,1,2,found,3\n"),
            "line 2, column 3 (found) = \"yes\": must be 1 or 0");
  EXPECT_EQ(csv_error(header + "0,A,0,1,2,found,3\n"),
            "line 2, column 3 (found) = \"0\": disagrees with status found");
  EXPECT_EQ(csv_error(header + "0,A,1,,2,found,3\n"),
            "line 2, column 4 (u) = \"\": empty, but the marker is found or predicted");
  EXPECT_EQ(csv_error(header + "-1,A,1,1,2,found,3\n"),
            "line 2, column 1 (frame) = \"-1\": must be a frame index, an integer >= 0");
  EXPECT_EQ(csv_error(header + "0,A,1,1,2\n"), "line 2 has 5 columns, the header 7");
  EXPECT_EQ(csv_error(header + frame0 + "0,D,0,,,missing,\n"),
            "line 6: frame 0 marker D appears twice");
  EXPECT_EQ(csv_error(header + "1,A,1,1,2,found,3\n"),
            "no row for frame 0 marker A; every frame 0..1 needs one row per marker A..D");
  EXPECT_EQ(csv_error(header + "99999999,A,1,1,2,found,3\n"),
            "no row for frame 0 marker A; every frame 0..99999999 needs one row per marker A..D");
  EXPECT_EQ(csv_error(""), "the file is empty");
  // Without status or size_px columns: found, predicted (u, v given) and missing.
  EXPECT_EQ(csv_error("frame,marker,found,u,v\n0,A,1,1,2\n0,B,0,3,4\n0,C,0,,\n0,D,1,5,6\n"),
            "no error");
}

}  // namespace
}  // namespace markerservo
