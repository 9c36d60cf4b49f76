#include "markerservo/config/config_edit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <optional>
#include <regex>
#include <sstream>
#include <vector>

#include "default_config_text.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) lines.push_back(line);
  return lines;
}

/// The text with the colour's one-line flow map rewritten, or empty when it is not written so.
std::string edit_flow_line(const std::string& yaml_text, const Colour& colour) {
  std::vector<std::string> lines = split_lines(yaml_text);
  const std::regex top_key(R"(^[A-Za-z_][A-Za-z0-9_]*\s*:.*$)");
  const std::regex entry("^(\\s+)" + colour.name + R"(\s*:\s*\{[^}]*\}(\s*#.*)?\s*$)");
  bool in_colours = false;
  int hits = 0;
  std::size_t at = 0;
  std::smatch m;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (std::regex_match(lines[i], top_key)) in_colours = lines[i].rfind("colours", 0) == 0;
    if (in_colours && std::regex_match(lines[i], m, entry)) {
      ++hits;
      at = i;
    }
  }
  if (hits != 1) return {};
  std::regex_match(lines[at], m, entry);
  const HsvRange& r = colour.hsv;
  // Keep the column of the values as the file aligns them: pad the key like the original.
  const std::string key_part = m[1].str() + colour.name + ":";
  const std::size_t brace = lines[at].find('{');
  const std::string pad(brace > key_part.size() ? brace - key_part.size() : 1, ' ');
  lines[at] =
      fmt::format("{}{}{{print: \"{}\", h: [{}, {}], s: [{}, {}], v: [{}, {}]}}{}", key_part, pad,
                  to_hex(colour.print), r.h_lo, r.h_hi, r.s_lo, r.s_hi, r.v_lo, r.v_hi, m[2].str());
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

/// A line `indent key: value  # comment` of a block map; value and comment as written.
struct KeyLine {
  std::string indent, key, value, comment;
  std::size_t value_column = 0;
};

std::optional<KeyLine> key_line(const std::string& line) {
  static const std::regex pattern(R"(^(\s+)([A-Za-z_][A-Za-z0-9_]*)\s*:(\s*)(.*)$)");
  std::smatch m;
  if (!std::regex_match(line, m, pattern)) return std::nullopt;
  KeyLine k{m[1].str(), m[2].str(), m[4].str(), "", 0};
  k.value_column = static_cast<std::size_t>(m.position(4));
  // A comment starts at a '#' after white space; the camera's values hold no '#'.
  const std::size_t hash = k.value.find(" #");
  if (k.value.rfind('#', 0) == 0) {
    k.comment = k.value;
    k.value.clear();
  } else if (hash != std::string::npos) {
    std::size_t end = hash;
    while (end > 0 && std::isspace(static_cast<unsigned char>(k.value[end - 1])) != 0) --end;
    k.comment = k.value.substr(end);
    k.value = k.value.substr(0, end);
  }
  while (!k.value.empty() && std::isspace(static_cast<unsigned char>(k.value.back())) != 0) {
    k.value.pop_back();
  }
  return k;
}

bool is_top_level(const std::string& line) {
  return !line.empty() && std::isspace(static_cast<unsigned char>(line[0])) == 0 && line[0] != '#';
}

/// The camera section's keys as calibrate-camera writes them, in order.
std::vector<std::pair<std::string, std::string>> camera_values(const CameraModel& c) {
  const auto& d = c.distortion;
  return {{"width", fmt::format("{}", c.width)},
          {"height", fmt::format("{}", c.height)},
          {"fx", fmt::format("{}", c.fx)},
          {"fy", fmt::format("{}", c.fy)},
          {"cx", fmt::format("{}", c.cx)},
          {"cy", fmt::format("{}", c.cy)},
          {"distortion", fmt::format("[{}, {}, {}, {}, {}]", d[0], d[1], d[2], d[3], d[4])}};
}

/// The text with the camera block's lines edited, or empty when it is not a block of one-line
/// keys.
std::string edit_camera_block(const std::string& yaml_text, const CameraModel& camera) {
  std::vector<std::string> lines = split_lines(yaml_text);
  const std::vector<std::pair<std::string, std::string>> values = camera_values(camera);
  const std::regex header(R"(^camera\s*:\s*(#.*)?$)");
  std::size_t start = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (!is_top_level(lines[i]) || lines[i].rfind("camera", 0) != 0) continue;
    if (!std::regex_match(lines[i], header)) return {};  // a flow map or a scalar
    if (start != lines.size()) return {};                // twice
    start = i;
  }
  std::string out;
  if (start == lines.size()) {
    for (const std::string& l : lines) out += l + "\n";
    out += "\ncamera:\n";
    for (const auto& [key, value] : values) out += fmt::format("  {}: {}\n", key, value);
    return out;
  }
  std::size_t end = start + 1;
  while (end < lines.size() && !is_top_level(lines[end])) ++end;
  std::string indent;
  std::size_t column = 0;
  std::vector<std::string> block;
  std::optional<std::size_t> insert_at;  // where hfov_deg or calibration_file was
  std::size_t after_last_key = 0;
  std::vector<bool> written(values.size(), false);
  for (std::size_t i = start + 1; i < end; ++i) {
    const std::optional<KeyLine> k = key_line(lines[i]);
    if (!k) {
      // A comment, a blank line or a nested value (a multi-line list): only the first two
      // can be left as they are.
      const std::size_t first = lines[i].find_first_not_of(" \t");
      if (first != std::string::npos && lines[i][first] != '#') return {};
      block.push_back(lines[i]);
      continue;
    }
    if (indent.empty()) indent = k->indent;
    if (k->indent != indent) return {};
    if (k->value.empty()) return {};  // a value on the lines below
    if (column == 0) column = k->value_column;
    if (k->key == "hfov_deg" || k->key == "calibration_file") {
      if (!insert_at) insert_at = block.size();
      continue;
    }
    const auto it = std::find_if(values.begin(), values.end(),
                                 [&](const auto& v) { return v.first == k->key; });
    if (it == values.end()) {
      block.push_back(lines[i]);
    } else {
      written[static_cast<std::size_t>(it - values.begin())] = true;
      const std::string key_part = k->indent + k->key + ":";
      const std::string pad(
          k->value_column > key_part.size() ? k->value_column - key_part.size() : 1, ' ');
      // Keep the comment's column when the new value fits before it.
      std::string line = key_part + pad + it->second;
      if (!k->comment.empty()) {
        const std::size_t old_width = k->value_column + k->value.size();
        const std::size_t gap = k->comment.find('#');
        const std::size_t target = old_width + gap;
        line += std::string(target > line.size() ? target - line.size() : 1, ' ') +
                k->comment.substr(gap);
      }
      block.push_back(line);
    }
    after_last_key = block.size();
  }
  if (indent.empty()) indent = "  ";
  if (column == 0) column = indent.size() + 12;
  std::vector<std::string> missing;
  for (std::size_t v = 0; v < values.size(); ++v) {
    if (written[v]) continue;
    const std::string key_part = indent + values[v].first + ":";
    missing.push_back(key_part +
                      std::string(column > key_part.size() ? column - key_part.size() : 1, ' ') +
                      values[v].second);
  }
  const std::size_t at = insert_at.value_or(after_last_key);
  block.insert(block.begin() + static_cast<std::ptrdiff_t>(at), missing.begin(), missing.end());
  for (std::size_t i = 0; i <= start; ++i) out += lines[i] + "\n";
  for (const std::string& l : block) out += l + "\n";
  for (std::size_t i = end; i < lines.size(); ++i) out += lines[i] + "\n";
  return out;
}

}  // namespace

CameraModel rounded_intrinsics(const CameraModel& camera) {
  CameraModel c = camera;
  // Divided by a power of ten, not multiplied by its inverse: the nearest double to the
  // decimal written, so that the file reads back to exactly these values.
  for (double* v : {&c.fx, &c.fy, &c.cx, &c.cy}) *v = std::round(*v * 1e3) / 1e3;
  for (double& k : c.distortion) k = std::round(k * 1e7) / 1e7 + 0.0;
  return c;
}

ConfigEdit set_camera_intrinsics(const std::string& yaml_text, const CameraModel& camera,
                                 const std::string& origin) {
  const Config old = parse_config(yaml_text, origin);
  Config expected = old;
  expected.camera = rounded_intrinsics(camera);
  const std::string edited = edit_camera_block(yaml_text, expected.camera);
  if (!edited.empty()) {
    try {
      if (parse_config(edited, origin) == expected) return {edited, true};
    } catch (const Error&) {
      // The line edit broke the file in a way the pattern did not foresee: write it whole.
    }
  }
  // to_yaml of a camera out of the configuration's ranges would not read back: say so.
  const std::string whole = to_yaml(expected);
  static_cast<void>(parse_config(whole, origin));
  return {whole, false};
}

const char* default_config_text() { return kDefaultConfigText; }

ConfigEdit set_colour_range(const std::string& yaml_text, const std::string& name,
                            const HsvRange& range, const std::string& origin) {
  const Config old = parse_config(yaml_text, origin);
  Config expected = old;
  std::vector<std::string> names;
  Colour* target = nullptr;
  for (Colour& c : expected.board.colours) {
    names.push_back(c.name);
    if (c.name == name) target = &c;
  }
  if (target == nullptr) {
    throw Error(fmt::format("{}: must be one of the configured colours ({})", name,
                            fmt::join(names, ", ")));
  }
  target->hsv = range;
  const bool plain_name = std::all_of(name.begin(), name.end(),
                                      [](unsigned char c) { return std::isalnum(c) || c == '_'; });
  const std::string edited = plain_name ? edit_flow_line(yaml_text, *target) : std::string();
  if (!edited.empty()) {
    try {
      if (parse_config(edited, origin) == expected) return {edited, true};
    } catch (const Error&) {
      // The line edit broke the file in a way the pattern did not foresee: write it whole.
    }
  }
  return {to_yaml(expected), false};
}

}  // namespace markerservo
