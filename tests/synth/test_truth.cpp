#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("markerservo_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(Truth, CsvRoundTrip) {
  const Config c = default_config();
  const Scenario s("combined", 4);
  std::vector<FrameTruth> frames;
  for (int i = 0; i < 50; ++i) {
    frames.push_back(compute_truth(c.camera, c.board, s.at(i * 0.2), s.at(0).T_camera_board, i,
                                   i * 0.2, 0.5 * i));
  }
  const auto path = temp_file("truth.csv");
  write_truth_csv(path, frames);
  const std::vector<FrameTruth> back = read_truth_csv(path);
  ASSERT_EQ(back.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(back[i].frame, frames[i].frame);
    EXPECT_EQ(back[i].phase, frames[i].phase);
    EXPECT_LT((back[i].displacement - frames[i].displacement).norm(), 1e-8);
    EXPECT_TRUE(back[i].T_camera_board.isApprox(frames[i].T_camera_board, 1e-8));
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_LT((back[i].markers[k].uv - frames[i].markers[k].uv).norm(), 1e-4);
      EXPECT_NEAR(back[i].markers[k].visibility, frames[i].markers[k].visibility, 1e-4);
    }
  }
  std::filesystem::remove(path);
}

TEST(Truth, BadCsvNamesTheLineAndColumn) {
  const auto path = temp_file("bad.csv");
  {
    std::ofstream out(path);
    out << "frame,time,phase,tx,ty,tz,qw,qx,qy,qz,dx,dy,dz,rx,ry,rz,A_u,A_v,A_vis,B_u,B_v,B_vis,"
           "C_u,C_v,C_vis,D_u,D_v,D_vis,blur_px\n";
    out << "0,0,still,0,0,0.8,1,0,0,0,0,0,0,0,0,0,1,2,1,3,4,1,5,6,1,7,8,1,0\n";
    out << "1,0.03,still,0,0,0.8,1,0,0,0,0,0,0,0,0,0,1,2,1,3,4,1,5,6,1,7,x8,1,0\n";
  }
  try {
    static_cast<void>(read_truth_csv(path));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": line 3, column 27 = \"x8\": not a number");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace markerservo
