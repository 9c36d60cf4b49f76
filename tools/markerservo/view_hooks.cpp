#include "view_hooks.hpp"

#include <fmt/format.h>

#include <cctype>
#include <sstream>
#include <vector>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::string trim(const std::string& s) {
  const std::size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  const std::size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

bool parse_int(const std::string& text, int& out) {
  if (text.empty() || text.size() > 9) return false;
  for (const char c : text) {
    if (std::isdigit(static_cast<unsigned char>(c)) == 0) return false;
  }
  out = std::stoi(text);
  return true;
}

}  // namespace

KeyScript parse_key_script(const std::string& text) {
  KeyScript keys;
  std::stringstream ss(text);
  std::string item;
  const auto bad = [&](const std::string& why) {
    return Error(fmt::format("--keys = \"{}\": {}", text, why));
  };
  while (std::getline(ss, item, ',')) {
    const std::size_t at = item.rfind('@');
    if (at == std::string::npos) throw bad("each item must be KEY@FRAME, e.g. a@10");
    const std::string raw_key = item.substr(0, at);
    const std::string key = trim(raw_key);
    // FRAME, or FROM-TO for a key held down (the OS's auto-repeat sends it every frame).
    const std::string frames = trim(item.substr(at + 1));
    const std::size_t dash = frames.find('-');
    int frame = 0, last = 0;
    if (!parse_int(trim(frames.substr(0, dash)), frame) ||
        (dash != std::string::npos && !parse_int(trim(frames.substr(dash + 1)), last))) {
      throw bad(fmt::format("\"{}\": FRAME must be a non-negative integer or FROM-TO", trim(item)));
    }
    if (dash == std::string::npos) last = frame;
    if (last < frame) throw bad(fmt::format("\"{}\": TO must not be before FROM", trim(item)));
    int code = 0;
    if (key == "space" || (key.empty() && !raw_key.empty())) {
      code = ' ';
    } else if (key == "esc") {
      code = 27;
    } else if (key.size() == 1 && std::isprint(static_cast<unsigned char>(key[0])) != 0) {
      code = static_cast<unsigned char>(key[0]);
    } else {
      throw bad(fmt::format("\"{}\": KEY must be one character, space or esc", trim(item)));
    }
    for (int f = frame; f <= last; ++f) {
      if (!keys.emplace(f, code).second) throw bad(fmt::format("two keys at frame {}", f));
    }
  }
  return keys;
}

ScreenshotSpec parse_screenshot_spec(const std::string& text) {
  const std::size_t at = text.rfind('@');
  ScreenshotSpec spec;
  if (at == std::string::npos || at == 0 || !parse_int(text.substr(at + 1), spec.frame)) {
    throw Error(fmt::format("--screenshot = {}: must be FILE@FRAME, e.g. view.png@30", text));
  }
  spec.file = text.substr(0, at);
  return spec;
}

cv::Rect parse_roi(const std::string& text) {
  std::stringstream ss(text);
  std::string item;
  std::vector<int> v;
  while (std::getline(ss, item, ',')) {
    int n = 0;
    if (!parse_int(trim(item), n)) {
      v.clear();
      break;
    }
    v.push_back(n);
  }
  if (v.size() != 4 || v[2] <= 0 || v[3] <= 0) {
    throw Error(fmt::format("--roi = {}: must be x,y,w,h in pixels with w, h > 0", text));
  }
  return {v[0], v[1], v[2], v[3]};
}

}  // namespace markerservo
