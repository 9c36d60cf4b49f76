// Writing one colour's range into a config text (config/config_edit.hpp).
#include <gtest/gtest.h>

#include <algorithm>

#include "markerservo/config/config_edit.hpp"
#include "markerservo/core/error.hpp"

namespace {

using namespace markerservo;

TEST(ConfigEdit, TheDefaultFileKeepsItsCommentsAndChangesOnlyThatColour) {
  const std::string text = default_config_text();
  const HsvRange range{172, 6, 110, 255, 60, 255};
  const ConfigEdit edit = set_colour_range(text, "red", range);
  EXPECT_TRUE(edit.comments_kept);
  EXPECT_NE(edit.text.find("# A hue range with h[0] > h[1] wraps through 0 (red)."),
            std::string::npos);
  EXPECT_NE(
      edit.text.find("red:    {print: \"#d42a2a\", h: [172, 6], s: [110, 255], v: [60, 255]}"),
      std::string::npos)
      << edit.text;
  Config expected = default_config();
  expected.board.colours[0].hsv = range;
  ASSERT_EQ(expected.board.colours[0].name, "red");
  EXPECT_EQ(parse_config(edit.text), expected);
}

TEST(ConfigEdit, ABlockStyleColourIsRewrittenWhole) {
  std::string text = to_yaml(default_config());  // block maps, no comments
  const HsvRange range{20, 40, 80, 255, 100, 255};
  const ConfigEdit edit = set_colour_range(text, "yellow", range);
  Config expected = default_config();
  for (Colour& c : expected.board.colours) {
    if (c.name == "yellow") c.hsv = range;
  }
  EXPECT_EQ(parse_config(edit.text), expected);
}

TEST(ConfigEdit, AnUnknownColourNamesTheConfiguredOnes) {
  try {
    (void)set_colour_range(default_config_text(), "purple", {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "purple: must be one of the configured colours (red, yellow, green, "
                 "blue, black)");
  }
}

CameraModel calibrated_camera() {
  CameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = 600.01234;
  c.fy = 605.98765;
  c.cx = 324.7777;
  c.cy = 236.2222;
  c.distortion = {-0.2000123456, 0.00031, 1e-9, -0.0001, 0};
  return c;
}

/// The number of lines of `text`.
std::size_t count_lines(const std::string& text) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

TEST(ConfigEdit, TheCameraIntrinsicsReplaceTheFieldOfViewAndKeepTheComments) {
  const std::string text = default_config_text();
  const ConfigEdit edit = set_camera_intrinsics(text, calibrated_camera());
  EXPECT_TRUE(edit.comments_kept);
  // Every line but the camera's is as it was: the colours' comments, the width's comment.
  EXPECT_NE(edit.text.find("# A hue range with h[0] > h[1] wraps through 0 (red)."),
            std::string::npos);
  EXPECT_NE(edit.text.find("  width: 640          # image width [px]\n"), std::string::npos)
      << edit.text;
  EXPECT_NE(edit.text.find("  fx:    600.012\n"), std::string::npos) << edit.text;
  EXPECT_NE(edit.text.find("  cy:    236.222\n"), std::string::npos) << edit.text;
  // Aligned with the width's value; a longer list pushes its comment along.
  EXPECT_NE(edit.text.find("  distortion: [-0.2000123, 0.00031, 0, -0.0001, 0] # k1 k2 p1 p2 k3\n"),
            std::string::npos)
      << edit.text;
  EXPECT_EQ(edit.text.find("hfov_deg"), std::string::npos);
  // hfov_deg's line became four lines.
  EXPECT_EQ(count_lines(edit.text), count_lines(text) + 3);
  Config expected = default_config();
  expected.camera = rounded_intrinsics(calibrated_camera());
  EXPECT_EQ(parse_config(edit.text), expected);
  EXPECT_DOUBLE_EQ(expected.camera.fx, 600.012);
  // Written again, the lines are replaced in place.
  CameraModel again = calibrated_camera();
  again.fx = 610;
  const ConfigEdit second = set_camera_intrinsics(edit.text, again);
  EXPECT_TRUE(second.comments_kept);
  EXPECT_EQ(count_lines(second.text), count_lines(edit.text));
  EXPECT_NE(second.text.find("  fx:    610\n"), std::string::npos) << second.text;
}

TEST(ConfigEdit, AFileWithoutACameraGetsOneAndKeepsItsComments) {
  const std::string text = "# my servo\nservo:\n  law: pose   # the pose law\n";
  const ConfigEdit edit = set_camera_intrinsics(text, calibrated_camera());
  EXPECT_TRUE(edit.comments_kept);
  EXPECT_EQ(edit.text.rfind(text, 0), 0U) << edit.text;
  EXPECT_EQ(parse_config(edit.text).camera, rounded_intrinsics(calibrated_camera()));
}

TEST(ConfigEdit, AFlowMapCameraIsRewrittenWhole) {
  const std::string text = "camera: {width: 640, height: 480, hfov_deg: 70}  # flow\n";
  const ConfigEdit edit = set_camera_intrinsics(text, calibrated_camera());
  EXPECT_FALSE(edit.comments_kept);
  EXPECT_EQ(parse_config(edit.text).camera, rounded_intrinsics(calibrated_camera()));
}

TEST(ConfigEdit, AnOutOfRangeCameraIsRefusedWithTheKey) {
  CameraModel c = calibrated_camera();
  c.distortion[0] = -12;
  EXPECT_THROW(
      {
        try {
          static_cast<void>(set_camera_intrinsics(default_config_text(), c));
        } catch (const Error& e) {
          EXPECT_NE(std::string(e.what()).find("camera.distortion[0] = -12"), std::string::npos)
              << e.what();
          throw;
        }
      },
      Error);
}

}  // namespace
