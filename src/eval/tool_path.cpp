#include "markerservo/eval/tool_path.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

#include "markerservo/core/error.hpp"
#include "markerservo/eval/plot.hpp"

namespace markerservo {

ToolPathSummary summarise_tool_path(const std::vector<ToolPoseSample>& path) {
  ToolPathSummary s;
  if (path.size() < 2) return s;
  s.moved = path.back().p_base_tool - path.front().p_base_tool;
  for (std::size_t k = 1; k < path.size(); ++k) {
    s.travelled += (path[k].p_base_tool - path[k - 1].p_base_tool).norm();
  }
  return s;
}

void write_tool_path_csv(const std::vector<ToolPoseSample>& path,
                         const std::filesystem::path& csv) {
  std::ofstream out(csv);
  if (!out) throw Failure(fmt::format("{}: cannot write this file", csv.string()));
  out << "time_s,valid,x,y,z,qw,qx,qy,qz\n";
  for (const ToolPoseSample& s : path) {
    out << fmt::format("{:.4f},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", s.time_s,
                       s.valid ? 1 : 0, s.p_base_tool.x(), s.p_base_tool.y(), s.p_base_tool.z(),
                       s.q_base_tool.w(), s.q_base_tool.x(), s.q_base_tool.y(), s.q_base_tool.z());
  }
  if (!out) throw Failure(fmt::format("{}: writing failed", csv.string()));
}

void write_tool_path_plot(const std::vector<ToolPoseSample>& path, const std::filesystem::path& png,
                          const std::string& title) {
  if (path.empty()) throw Error("tool path plot: the arm took no commands");
  LinePlot plot;
  plot.title = title;
  plot.x_label = "time [s]";
  plot.y_label = "tool centre from its start, base frame [mm]";
  plot.x_min = path.front().time_s;
  plot.x_max = std::max(path.back().time_s, plot.x_min + 1e-3);
  const PlotColour colours[3] = {{0.85, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.3, 0.85}};
  const char* names[3] = {"x", "y", "z"};
  double lo = -1, hi = 1;
  // The spans of invalid commands, each from its first command to the next valid one: the
  // simulated arm stands still over exactly these.
  EventRow halted{"halted", {0.5, 0.5, 0.5}, {}, {}};
  for (int axis = 0; axis < 3; ++axis) {
    LineSeries s{names[axis], colours[axis], {}, {}, 1.4};
    for (const ToolPoseSample& p : path) {
      const double mm = 1000.0 * (p.p_base_tool[axis] - path.front().p_base_tool[axis]);
      s.x.push_back(p.time_s);
      s.y.push_back(mm);
      lo = std::min(lo, mm);
      hi = std::max(hi, mm);
    }
    plot.series.push_back(std::move(s));
  }
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (path[k].valid) continue;
    const std::size_t first = k;
    while (k + 1 < path.size() && !path[k + 1].valid) ++k;
    halted.x.push_back(path[first].time_s);
    halted.x_end.push_back(k + 1 < path.size() ? path[k + 1].time_s : path[k].time_s);
  }
  plot.events.push_back(std::move(halted));
  const double margin = 0.05 * (hi - lo);
  plot.y_min = lo - margin;
  plot.y_max = hi + margin;
  plot.y_reference = {0.0};
  write_line_plot(plot, png);
}

}  // namespace markerservo
