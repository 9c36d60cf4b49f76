#pragma once

#include <filesystem>
#include <vector>

#include "markerservo/robot/sim_arm_sink.hpp"

namespace markerservo {

/// Where a tool path went.
struct ToolPathSummary {
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();  ///< last position minus first, base frame [m]
  double travelled = 0;                             ///< length of the path [m]
};

/// The displacement and the length of a tool path (zero for fewer than two samples).
[[nodiscard]] ToolPathSummary summarise_tool_path(const std::vector<ToolPoseSample>& path);

/// Writes the simulated arm's tool path: time_s,valid,x,y,z [m],qw,qx,qy,qz (base frame).
/// Throws Error when the file cannot be written.
void write_tool_path_csv(const std::vector<ToolPoseSample>& path, const std::filesystem::path& csv);

/// Plots the tool centre's x, y, z relative to its start [mm] over time, with the periods
/// without motion (invalid commands) marked. Throws Error for an empty path or a file that
/// cannot be written.
void write_tool_path_plot(const std::vector<ToolPoseSample>& path, const std::filesystem::path& png,
                          const std::string& title);

}  // namespace markerservo
