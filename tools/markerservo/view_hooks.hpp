#pragma once

// The windows' test hooks and the calibration's region, as the command line gives them
// (--keys, --screenshot, --roi).
#include <map>
#include <opencv2/core.hpp>
#include <string>

namespace markerservo {

/// Key presses injected at frame numbers, the test hook of the windows: frame -> key code as
/// cv::waitKey returns it (' ' for space, 27 for Esc).
using KeyScript = std::map<int, int>;

/// Parses "a@10, space@20-45, q@50": comma-separated KEY@FRAME, KEY one printable character,
/// `space` (or a blank) or `esc`, FRAME a non-negative integer or FROM-TO, the key at every
/// frame from FROM to TO (a key held down, as the OS's auto-repeat sends it). Throws Error
/// ("--keys = TEXT: ...") on anything else or on two keys at one frame.
[[nodiscard]] KeyScript parse_key_script(const std::string& text);

/// A screenshot request "FILE@N": write the window's image at frame N.
struct ScreenshotSpec {
  std::string file;  ///< image file, its type from the extension (cv::imwrite)
  int frame = 0;     ///< frame number, counting from 0
};

/// Parses "FILE@N"; throws Error ("--screenshot = TEXT: must be FILE@FRAME ...") otherwise.
[[nodiscard]] ScreenshotSpec parse_screenshot_spec(const std::string& text);

/// Parses "x,y,w,h" [px] with w, h > 0; throws Error ("--roi = TEXT: ...") otherwise.
[[nodiscard]] cv::Rect parse_roi(const std::string& text);

}  // namespace markerservo
