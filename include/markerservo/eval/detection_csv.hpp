#pragma once

#include <filesystem>
#include <fstream>
#include <vector>

#include "markerservo/markers/detection.hpp"

namespace markerservo {

/// Writes the CSV of `markerservo detect`, a row per frame and marker A..D:
/// `frame,marker,found,u,v,status,size_px`. found is 1 or 0; u, v [px] are empty when the
/// marker is missing and filled for a predicted one (status predicted, found 0); size_px [px]
/// is empty unless found. Rows are written as frames come, so a long run can be followed.
class DetectionCsvWriter {
 public:
  /// Opens `path` and writes the header; throws Error when it cannot be written.
  explicit DetectionCsvWriter(const std::filesystem::path& path);

  /// Appends the four rows of frame `frame`; throws Error when the write fails.
  void write(int frame, const Detection& detection);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

/// Writes all detections, frame i being detections[i]; throws Error on a failed write.
void write_detection_csv(const std::filesystem::path& path,
                         const std::vector<Detection>& detections);

/// Reads a detection CSV: the columns are found by the header's names; frame, marker, found,
/// u and v are required, status and size_px optional (without status, a row with u and v but
/// found 0 is predicted). Every frame 0..N-1 must have one row per marker A..D. Throws Error
/// naming the file, the line and the column on bad input.
[[nodiscard]] std::vector<Detection> read_detection_csv(const std::filesystem::path& path);

}  // namespace markerservo
