#include "markerservo/eval/detection_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>

#include "markerservo/core/board.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

std::vector<std::string> split_cells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t begin = 0;
  while (true) {
    const std::size_t end = line.find(',', begin);
    cells.push_back(line.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) return cells;
    begin = end + 1;
  }
}

const char* status_name(MarkerStatus s) {
  switch (s) {
    case MarkerStatus::found:
      return "found";
    case MarkerStatus::predicted:
      return "predicted";
    case MarkerStatus::missing:
      break;
  }
  return "missing";
}

}  // namespace

DetectionCsvWriter::DetectionCsvWriter(const std::filesystem::path& path)
    : path_(path), out_(path) {
  if (!out_) throw Failure(fmt::format("{}: cannot write this file", path.string()));
  out_ << "frame,marker,found,u,v,status,size_px\n";
}

void DetectionCsvWriter::write(int frame, const Detection& detection) {
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerObservation& m = detection.markers[k];
    const bool found = m.status == MarkerStatus::found;
    const std::string uv = m.status == MarkerStatus::missing
                               ? std::string(",")
                               : fmt::format("{:.4f},{:.4f}", m.uv.x(), m.uv.y());
    const std::string size = found ? fmt::format("{:.3f}", m.size_px) : std::string();
    out_ << fmt::format("{},{},{},{},{},{}\n", frame, kMarkerNames[k], found ? 1 : 0, uv,
                        status_name(m.status), size);
  }
  if (!out_) throw Failure(fmt::format("{}: write failed", path_.string()));
}

void write_detection_csv(const std::filesystem::path& path,
                         const std::vector<Detection>& detections) {
  DetectionCsvWriter writer(path);
  for (std::size_t i = 0; i < detections.size(); ++i)
    writer.write(static_cast<int>(i), detections[i]);
}

std::vector<Detection> read_detection_csv(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("{}: cannot read this file", file));
  std::string line;
  if (!std::getline(in, line)) throw Error(fmt::format("{}: the file is empty", file));
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = split_cells(line);
  const auto column = [&](const char* name) -> std::optional<std::size_t> {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) return std::nullopt;
    return static_cast<std::size_t>(it - header.begin());
  };
  std::array<std::size_t, 5> required{};
  const std::array<const char*, 5> required_names{"frame", "marker", "found", "u", "v"};
  for (std::size_t i = 0; i < required.size(); ++i) {
    const std::optional<std::size_t> c = column(required_names[i]);
    if (!c) {
      throw Error(
          fmt::format("{}: line 1 has no column \"{}\"; a detection CSV "
                      "needs frame,marker,found,u,v",
                      file, required_names[i]));
    }
    required[i] = *c;
  }
  const auto [c_frame, c_marker, c_found, c_u, c_v] = required;
  const std::optional<std::size_t> c_status = column("status");
  const std::optional<std::size_t> c_size = column("size_px");

  // By frame, so that a stray huge frame number costs a row, not a vector that long.
  std::map<std::size_t, std::array<std::optional<MarkerObservation>, 4>> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> cells = split_cells(line);
    if (cells.size() != header.size()) {
      throw Error(fmt::format("{}: line {} has {} columns, the header {}", file, line_no,
                              cells.size(), header.size()));
    }
    const auto bad = [&](std::size_t c, const std::string& what) {
      return Error(fmt::format("{}: line {}, column {} ({}) = \"{}\": {}", file, line_no, c + 1,
                               header[c], cells[c], what));
    };
    const auto number = [&](std::size_t c) {
      try {
        std::size_t used = 0;
        const double v = std::stod(cells[c], &used);
        if (used == cells[c].size() && std::isfinite(v)) return v;
      } catch (const std::exception&) {
      }
      throw bad(c, "not a finite number");
    };
    const double frame_value = number(c_frame);
    if (frame_value < 0 || frame_value > 1e8 || frame_value != std::floor(frame_value)) {
      throw bad(c_frame, "must be a frame index, an integer >= 0");
    }
    const auto frame = static_cast<std::size_t>(frame_value);
    const std::string& name = cells[c_marker];
    const auto it =
        std::find(kMarkerNames.begin(), kMarkerNames.end(), name.size() == 1 ? name[0] : '?');
    if (it == kMarkerNames.end()) throw bad(c_marker, "must be A, B, C or D");
    const auto k = static_cast<std::size_t>(it - kMarkerNames.begin());
    if (cells[c_found] != "0" && cells[c_found] != "1") throw bad(c_found, "must be 1 or 0");
    const bool found = cells[c_found] == "1";
    const bool has_uv = !cells[c_u].empty() || !cells[c_v].empty();

    MarkerObservation m;
    if (c_status) {
      const std::string& s = cells[*c_status];
      if (s == "found") {
        m.status = MarkerStatus::found;
      } else if (s == "predicted") {
        m.status = MarkerStatus::predicted;
      } else if (s == "missing") {
        m.status = MarkerStatus::missing;
      } else {
        throw bad(*c_status, "must be found, predicted or missing");
      }
      if (found != (m.status == MarkerStatus::found)) {
        throw bad(c_found, "disagrees with status " + s);
      }
    } else {
      m.status = found    ? MarkerStatus::found
                 : has_uv ? MarkerStatus::predicted
                          : MarkerStatus::missing;
    }
    if (m.status != MarkerStatus::missing) {
      if (cells[c_u].empty()) throw bad(c_u, "empty, but the marker is found or predicted");
      if (cells[c_v].empty()) throw bad(c_v, "empty, but the marker is found or predicted");
      m.uv = {number(c_u), number(c_v)};
    }
    if (c_size && !cells[*c_size].empty()) {
      m.size_px = number(*c_size);
      if (m.size_px < 0) throw bad(*c_size, "must be >= 0");
    }

    std::optional<MarkerObservation>& slot = rows[frame][k];
    if (slot) {
      throw Error(
          fmt::format("{}: line {}: frame {} marker {} appears twice", file, line_no, frame, name));
    }
    slot = m;
  }
  std::vector<Detection> detections;
  detections.reserve(rows.size());
  const std::size_t frames = rows.empty() ? 0 : rows.rbegin()->first + 1;
  for (std::size_t f = 0; f < frames; ++f) {
    const auto it_frame = rows.find(f);
    Detection d;
    for (std::size_t k = 0; k < 4; ++k) {
      if (it_frame == rows.end() || !it_frame->second[k]) {
        throw Error(
            fmt::format("{}: no row for frame {} marker {}; every frame "
                        "0..{} needs one row per marker A..D",
                        file, f, kMarkerNames[k], frames - 1));
      }
      d.markers[k] = *it_frame->second[k];
    }
    detections.push_back(d);
  }
  return detections;
}

}  // namespace markerservo
