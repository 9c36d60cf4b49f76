#include "markerservo/eval/twist_csv.hpp"

#include <fmt/format.h>

#include "markerservo/core/error.hpp"

namespace markerservo {

TwistCsvWriter::TwistCsvWriter(const std::filesystem::path& path) : path_(path), out_(path) {
  if (!out_) throw Failure(fmt::format("{}: cannot write this file", path.string()));
  out_ << "frame,valid,vx,vy,vz,wx,wy,wz,status,markers,dx,dy,dz,rx,ry,rz,"
          "robot_vx,robot_vy,robot_vz,robot_wx,robot_wy,robot_wz\n";
}

void TwistCsvWriter::write(int frame, const ServoOutput& o, const Vector6d& robot) {
  const Vector6d& t = o.twist;
  const Vector6d& d = o.displacement;
  out_ << fmt::format(
      "{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{},"
      "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},"
      "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n",
      frame, o.valid() ? 1 : 0, t[0], t[1], t[2], t[3], t[4], t[5], status_name(o.status), o.points,
      d[0], d[1], d[2], d[3], d[4], d[5], robot[0], robot[1], robot[2], robot[3], robot[4],
      robot[5]);
  if (!out_) throw Failure(fmt::format("{}: writing failed", path_.string()));
}

}  // namespace markerservo
