#include "markerservo/core/board.hpp"

#include <algorithm>

#include "markerservo/core/error.hpp"

namespace markerservo {

const Colour& BoardModel::colour(const std::string& colour_name) const {
  const auto it = std::find_if(colours.begin(), colours.end(),
                               [&](const Colour& c) { return c.name == colour_name; });
  if (it == colours.end()) {
    throw Error("board: colour '" + colour_name + "' is not defined in `colours`");
  }
  return *it;
}

std::array<Eigen::Vector3d, 4> BoardModel::marker_points() const {
  std::array<Eigen::Vector3d, 4> p;
  for (std::size_t i = 0; i < 4; ++i) {
    p[i] = {markers[i].position.x(), markers[i].position.y(), 0.0};
  }
  return p;
}

}  // namespace markerservo
