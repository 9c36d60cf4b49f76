// Writing one colour's range into a config text (config/config_edit.hpp).
#include <gtest/gtest.h>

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

}  // namespace
