#include "markerservo/core/sink_settings.hpp"

#include <cctype>
#include <string>

namespace markerservo {

bool is_ros_topic_name(const std::string& t) {
  if (t.size() < 2 || t.size() > kMaxRosTopicLength || t.front() != '/' || t.back() == '/') {
    return false;
  }
  bool token_start = true;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const auto c = static_cast<unsigned char>(t[i]);
    if (c == '/') {
      if (token_start) return false;  // "//"
      token_start = true;
      continue;
    }
    if (!(std::isalnum(c) || c == '_') || c > 127) return false;
    if (token_start && std::isdigit(c)) return false;
    token_start = false;
  }
  return true;
}

const std::string& ros_topic_name_rule() {
  static const std::string rule =
      "must be an absolute ROS 2 topic name: \"/\" and tokens of letters, digits and _ "
      "separated by single \"/\", no token starting with a digit, no trailing \"/\", at most " +
      std::to_string(kMaxRosTopicLength) + " characters";
  return rule;
}

}  // namespace markerservo
