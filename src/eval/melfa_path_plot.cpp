#include "markerservo/eval/melfa_path_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"

namespace markerservo {

void write_melfa_path_plot(const std::vector<MelfaSimSample>& path,
                           const std::filesystem::path& png, const std::string& title) {
  if (path.empty()) throw Error(fmt::format("{}: the path is empty", png.string()));
  LinePlot plot;
  plot.title = title;
  plot.x_label = "time [s]";
  plot.y_label = "TCP position relative to the start [mm]";
  plot.x_min = path.front().time_s;
  plot.x_max = std::max(path.back().time_s, plot.x_min + 1e-3);
  const Eigen::Vector3d p0 = path.front().p_tool;
  const std::array<PlotColour, 3> colours{PlotColour{0.85, 0.15, 0.1}, PlotColour{0.1, 0.6, 0.15},
                                          PlotColour{0.1, 0.3, 0.85}};
  const std::array<const char*, 3> names{"x", "y", "z"};
  double lo = -1, hi = 1;
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    LineSeries tool{fmt::format("tool {}", names[static_cast<std::size_t>(axis)]),
                    colours[static_cast<std::size_t>(axis)],
                    {},
                    {},
                    2.0};
    LineSeries target{fmt::format("target {}", names[static_cast<std::size_t>(axis)]),
                      colours[static_cast<std::size_t>(axis)],
                      {},
                      {},
                      0.8};
    for (const MelfaSimSample& s : path) {
      const double y_tool = 1000 * (s.p_tool[axis] - p0[axis]);
      const double y_target = 1000 * (s.p_target[axis] - p0[axis]);
      tool.x.push_back(s.time_s);
      tool.y.push_back(y_tool);
      target.x.push_back(s.time_s);
      target.y.push_back(y_target);
      lo = std::min({lo, y_tool, y_target});
      hi = std::max({hi, y_tool, y_target});
    }
    plot.series.push_back(std::move(tool));
    plot.series.push_back(std::move(target));
  }
  const double margin = 0.05 * (hi - lo);
  plot.y_min = lo - margin;
  plot.y_max = hi + margin;
  // Cycles in the error or ended state, and held (missed) cycles, as event rows.
  EventRow stopped{"error / ended", {0.6, 0.0, 0.0}, {}};
  for (const MelfaSimSample& s : path) {
    if (s.state == MelfaSimState::error || s.state == MelfaSimState::ended)
      stopped.x.push_back(s.time_s);
  }
  if (!stopped.x.empty()) plot.events.push_back(std::move(stopped));
  write_line_plot(plot, png);
}

}  // namespace markerservo
