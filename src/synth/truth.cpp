#include "markerservo/synth/truth.hpp"

#include <fmt/format.h>
#include <fmt/os.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "markerservo/core/error.hpp"
#include "markerservo/synth/hand.hpp"

namespace markerservo {

FrameTruth compute_truth(const CameraModel& camera, const BoardModel& board, const SceneState& mid,
                         const Eigen::Isometry3d& armed, int frame, double time, double blur_px) {
  FrameTruth t;
  t.frame = frame;
  t.time = time;
  t.phase = mid.phase;
  t.T_camera_board = mid.T_camera_board;
  t.displacement = board_displacement(armed, mid.T_camera_board);
  t.blur_px = blur_px;
  const HandShape hand(mid.hand, board);
  constexpr int kGrid = 12;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d c = board.markers[k].position;
    const Eigen::Vector3d p = mid.T_camera_board * Eigen::Vector3d(c.x(), c.y(), 0.0);
    MarkerTruth& m = t.markers[k];
    m.uv = p.z() > 0 ? camera.project(p) : Eigen::Vector2d(-1e9, -1e9);
    int seen = 0;
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const Eigen::Vector2d q = c + board.inner_size * Eigen::Vector2d((i + 0.5) / kGrid - 0.5,
                                                                         (j + 0.5) / kGrid - 0.5);
        if (hand.front(q.cast<float>()) > 0) continue;
        const Eigen::Vector3d pq = mid.T_camera_board * Eigen::Vector3d(q.x(), q.y(), 0.0);
        if (pq.z() <= 0) continue;
        const Eigen::Vector2d uv = camera.project(pq);
        if (uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() <= camera.width - 0.5 &&
            uv.y() <= camera.height - 0.5) {
          ++seen;
        }
      }
    }
    m.visibility = static_cast<double>(seen) / (kGrid * kGrid);
  }
  return t;
}

Detection ideal_detection(const CameraModel& camera, const BoardModel& board,
                          const Eigen::Isometry3d& T_camera_board) {
  Detection d;
  const auto points = board.marker_points();
  const double f = std::sqrt(camera.fx * camera.fy);
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d p = T_camera_board * points[i];
    if (!(p.z() > 0)) continue;
    const Eigen::Vector2d uv = camera.project(p);
    if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > camera.width - 0.5 ||
        uv.y() > camera.height - 0.5) {
      continue;
    }
    d.markers[i] = {MarkerStatus::found, uv, f * board.outer_size / p.z()};
  }
  return d;
}

void write_truth_csv(const std::filesystem::path& path, const std::vector<FrameTruth>& frames) {
  std::ofstream out(path);
  if (!out) throw Failure(fmt::format("{}: cannot write this file", path.string()));
  out << "frame,time,phase,tx,ty,tz,qw,qx,qy,qz,dx,dy,dz,rx,ry,rz";
  for (char m : kMarkerNames) out << fmt::format(",{0}_u,{0}_v,{0}_vis", m);
  out << ",blur_px\n";
  for (const FrameTruth& f : frames) {
    const Eigen::Vector3d t = f.T_camera_board.translation();
    const Eigen::Quaterniond q(f.T_camera_board.linear());
    out << fmt::format("{},{:.6f},{},{:.9f},{:.9f},{:.9f},{:.12f},{:.12f},{:.12f},{:.12f}", f.frame,
                       f.time, f.phase, t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z());
    for (int i = 0; i < 6; ++i) out << fmt::format(",{:.9f}", f.displacement[i]);
    for (const MarkerTruth& m : f.markers) {
      out << fmt::format(",{:.5f},{:.5f},{:.4f}", m.uv.x(), m.uv.y(), m.visibility);
    }
    out << fmt::format(",{:.3f}\n", f.blur_px);
  }
  if (!out) throw Failure(fmt::format("{}: write failed", path.string()));
}

std::vector<FrameTruth> read_truth_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("{}: cannot read this file", path.string()));
  std::string line;
  std::getline(in, line);
  if (line.rfind("frame,time,phase,", 0) != 0) {
    throw Error(fmt::format("{}: line 1 is not a markerservo truth header", path.string()));
  }
  constexpr std::size_t kColumns = 16 + 12 + 1;
  std::vector<FrameTruth> frames;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() != kColumns) {
      throw Error(fmt::format("{}: line {} has {} columns, expected {}", path.string(), line_no,
                              cells.size(), kColumns));
    }
    std::vector<double> v(kColumns, 0.0);
    for (std::size_t i = 0; i < kColumns; ++i) {
      if (i == 2) continue;
      try {
        std::size_t used = 0;
        v[i] = std::stod(cells[i], &used);
        if (used != cells[i].size()) throw std::invalid_argument("trailing text");
      } catch (const std::exception&) {
        throw Error(fmt::format("{}: line {}, column {} = \"{}\": not a number", path.string(),
                                line_no, i + 1, cells[i]));
      }
    }
    FrameTruth f;
    f.frame = static_cast<int>(v[0]);
    f.time = v[1];
    f.phase = cells[2];
    f.T_camera_board = Eigen::Isometry3d::Identity();
    f.T_camera_board.translation() = Eigen::Vector3d(v[3], v[4], v[5]);
    f.T_camera_board.linear() =
        Eigen::Quaterniond(v[6], v[7], v[8], v[9]).normalized().toRotationMatrix();
    for (int i = 0; i < 6; ++i) f.displacement[i] = v[10 + static_cast<std::size_t>(i)];
    for (std::size_t k = 0; k < 4; ++k) {
      f.markers[k].uv = {v[16 + 3 * k], v[17 + 3 * k]};
      f.markers[k].visibility = v[18 + 3 * k];
    }
    f.blur_px = v[28];
    frames.push_back(f);
  }
  return frames;
}

}  // namespace markerservo
