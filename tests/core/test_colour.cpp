#include <gtest/gtest.h>

#include "markerservo/core/colour.hpp"

namespace markerservo {
namespace {

TEST(HsvRange, PlainRangeIsABox) {
  const HsvRange green{45, 80, 100, 255, 40, 255};
  EXPECT_FALSE(green.wraps());
  EXPECT_TRUE(green.contains(60, 200, 200));
  EXPECT_FALSE(green.contains(44, 200, 200));
  EXPECT_FALSE(green.contains(60, 99, 200));
  EXPECT_FALSE(green.contains(60, 200, 39));
}

TEST(HsvRange, LowAboveHighWrapsThroughZeroForRed) {
  const HsvRange red{170, 10, 100, 255, 50, 255};
  EXPECT_TRUE(red.wraps());
  EXPECT_TRUE(red.contains(175, 200, 200));
  EXPECT_TRUE(red.contains(180, 200, 200));
  EXPECT_TRUE(red.contains(0, 200, 200));
  EXPECT_TRUE(red.contains(10, 200, 200));
  EXPECT_FALSE(red.contains(11, 200, 200));
  EXPECT_FALSE(red.contains(90, 200, 200));
}

TEST(Rgb, HexRoundTripAndRejectsGarbage) {
  Rgb c;
  ASSERT_TRUE(parse_hex_rgb("#1c4CC0", c));
  EXPECT_EQ(c, (Rgb{0x1c, 0x4c, 0xc0}));
  EXPECT_EQ(to_hex(c), "#1c4cc0");
  EXPECT_FALSE(parse_hex_rgb("1c4cc0", c));
  EXPECT_FALSE(parse_hex_rgb("#1c4cg0", c));
  EXPECT_FALSE(parse_hex_rgb("#1c4c", c));
}

}  // namespace
}  // namespace markerservo
