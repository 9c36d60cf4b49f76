#include "markerservo/config/config_edit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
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

}  // namespace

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
