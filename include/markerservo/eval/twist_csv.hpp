#pragma once

#include <filesystem>
#include <fstream>

#include "markerservo/servo_controller.hpp"

namespace markerservo {

/// Writes the CSV of `markerservo run`, one row per frame:
/// frame,valid,vx,vy,vz,wx,wy,wz (the controller twist before axis mapping [m/s, rad/s];
/// zeros when not valid), then status (ok | not_armed | too_few_markers | singular),
/// markers (measured markers used), dx,dy,dz,rx,ry,rz (the law's displacement estimate [m,
/// rad]) and robot_vx..robot_wz (the twist in the robot's axes).
class TwistCsvWriter {
 public:
  /// Opens `path`; throws Error when it cannot be written.
  explicit TwistCsvWriter(const std::filesystem::path& path);

  /// One row; `robot` is the twist after the axis map.
  void write(int frame, const ServoOutput& out, const Vector6d& robot);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace markerservo
