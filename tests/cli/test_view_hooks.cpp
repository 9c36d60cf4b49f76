// The windows' test hooks and the region as the command line gives them
// (tools/markerservo/view_hooks.hpp).
#include <gtest/gtest.h>

#include "support/error_of.hpp"
#include "view_hooks.hpp"

namespace {

using namespace markerservo;

using markerservo::test::error_of;

TEST(KeyScript, ParsesKeysAtFrames) {
  const KeyScript keys = parse_key_script("a@10, @20,space@21, q@50,esc@60");
  EXPECT_EQ(keys, (KeyScript{{10, 'a'}, {20, ' '}, {21, ' '}, {50, 'q'}, {60, 27}}));
  EXPECT_EQ(parse_key_script(" @3-5,q@6"), (KeyScript{{3, ' '}, {4, ' '}, {5, ' '}, {6, 'q'}}));
}

TEST(KeyScript, RejectsWhatItCannotRead) {
  EXPECT_EQ(error_of([] { (void)parse_key_script("a10"); }),
            "--keys = \"a10\": each item must be KEY@FRAME, e.g. a@10");
  EXPECT_EQ(error_of([] { (void)parse_key_script("a@x"); }),
            "--keys = \"a@x\": \"a@x\": FRAME must be a non-negative integer or FROM-TO");
  EXPECT_EQ(error_of([] { (void)parse_key_script("a@5-3"); }),
            "--keys = \"a@5-3\": \"a@5-3\": TO must not be before FROM");
  EXPECT_EQ(error_of([] { (void)parse_key_script(" @1-3,q@3"); }),
            "--keys = \" @1-3,q@3\": two keys at frame 3");
  EXPECT_EQ(error_of([] { (void)parse_key_script("ab@1"); }),
            "--keys = \"ab@1\": \"ab@1\": KEY must be one character, space or esc");
  EXPECT_EQ(error_of([] { (void)parse_key_script("a@1,q@1"); }),
            "--keys = \"a@1,q@1\": two keys at frame 1");
}

TEST(Screenshot, ParsesFileAtFrame) {
  const ScreenshotSpec s = parse_screenshot_spec("out/view@1.png@30");
  EXPECT_EQ(s.file, "out/view@1.png");
  EXPECT_EQ(s.frame, 30);
  EXPECT_EQ(error_of([] { (void)parse_screenshot_spec("view.png"); }),
            "--screenshot = view.png: must be FILE@FRAME, e.g. view.png@30");
}

TEST(Roi, ParsesAndRejects) {
  EXPECT_EQ(parse_roi("10, 20,30,40"), cv::Rect(10, 20, 30, 40));
  EXPECT_EQ(error_of([] { (void)parse_roi("1,2,0,4"); }),
            "--roi = 1,2,0,4: must be x,y,w,h in pixels with w, h > 0");
  EXPECT_EQ(error_of([] { (void)parse_roi("1,2,3"); }),
            "--roi = 1,2,3: must be x,y,w,h in pixels with w, h > 0");
}

}  // namespace
