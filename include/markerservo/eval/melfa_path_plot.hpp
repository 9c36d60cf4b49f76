#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "markerservo/robot/melfa_sim.hpp"

namespace markerservo {

/// Plots a simulator path into a PNG: the tool's x, y, z [mm] over time [s] (solid) with the
/// commanded target (thin), relative to the first sample. Throws Error for an empty path or a
/// file that cannot be written.
void write_melfa_path_plot(const std::vector<MelfaSimSample>& path,
                           const std::filesystem::path& png,
                           const std::string& title = "MELFA simulator: tool path");

}  // namespace markerservo
