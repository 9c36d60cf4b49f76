#include "markerservo/core/camera_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

/// What a file's matrix holds: its shape and its numbers, row by row.
struct Matrix {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;
};

class CameraFile {
 public:
  explicit CameraFile(const std::filesystem::path& path) : path_(path.string()) {
    if (!std::filesystem::is_regular_file(path)) {
      throw Error(fmt::format("{}: no such calibration file", path_));
    }
    std::ifstream in(path, std::ios::binary);
    std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    if (!in && !in.eof()) throw Error(fmt::format("{}: cannot read this file", path_));
    // OpenCV's reader takes YAML only with its "%YAML:1.0" line, which ROS's camera_info
    // files (plain YAML) do not have; XML and JSON announce themselves.
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first == std::string::npos ||
        (text[first] != '%' && text[first] != '<' && text[first] != '{')) {
      text = "%YAML:1.0\n" + text;
    }
    try {
      if (!fs_.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY)) {
        throw Error(
            fmt::format("{}: cannot be read as a calibration file (OpenCV FileStorage "
                        "YAML, XML or JSON, or ROS camera_info YAML)",
                        path_));
      }
    } catch (const cv::Exception& e) {
      throw Error(
          fmt::format("{}: not an OpenCV FileStorage or ROS camera_info file: {}", path_, e.err));
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(fmt::format("{}: {} {}", path_, key, what));
  }

  cv::FileNode node(const std::string& key) const {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) fail(key, "is missing");
    return n;
  }

  int positive_integer(const std::string& key) const {
    const cv::FileNode n = node(key);
    if (!n.isInt() || static_cast<int>(n) < 1) fail(key, "must be an integer >= 1");
    return static_cast<int>(n);
  }

  Matrix matrix(const std::string& key) const {
    const cv::FileNode n = node(key);
    const std::string shape = "must be a matrix {rows, cols, data}";
    if (!n.isMap()) fail(key, shape);
    Matrix m;
    if (!n["rows"].isInt() || !n["cols"].isInt() || !n["data"].isSeq()) fail(key, shape);
    m.rows = static_cast<int>(n["rows"]);
    m.cols = static_cast<int>(n["cols"]);
    const cv::FileNode data = n["data"];
    if (m.rows < 1 || m.cols < 1 || static_cast<std::size_t>(m.rows) * m.cols != data.size()) {
      fail(key, fmt::format("has {} numbers in data for {} rows and {} cols", data.size(), m.rows,
                            m.cols));
    }
    for (std::size_t i = 0; i < data.size(); ++i) {
      const cv::FileNode v = data[static_cast<int>(i)];
      if (!v.isReal() && !v.isInt()) fail(key, fmt::format("data[{}] must be a number", i));
      const double x = static_cast<double>(v);
      if (!std::isfinite(x)) fail(key, fmt::format("data[{}] must be a finite number", i));
      m.data.push_back(x);
    }
    return m;
  }

  bool has(const std::string& key) const {
    const cv::FileNode n = fs_[key];
    return !n.empty() && !n.isNone();
  }

  std::string text(const std::string& key) const {
    const cv::FileNode n = node(key);
    if (!n.isString()) fail(key, "must be a string");
    return static_cast<std::string>(n);
  }

 private:
  std::string path_;
  cv::FileStorage fs_;
};

}  // namespace

CameraModel read_camera_file(const std::filesystem::path& path) {
  const CameraFile f(path);
  CameraModel c;
  c.width = f.positive_integer("image_width");
  c.height = f.positive_integer("image_height");

  const Matrix k = f.matrix("camera_matrix");
  if (k.rows != 3 || k.cols != 3) {
    f.fail("camera_matrix", fmt::format("is {}x{}: must be 3x3", k.rows, k.cols));
  }
  const auto K = [&](int r, int col) { return k.data[static_cast<std::size_t>(3 * r + col)]; };
  if (!(K(0, 0) > 0 && K(1, 1) > 0)) f.fail("camera_matrix", "must have fx, fy > 0");
  if (K(0, 1) != 0) {
    f.fail("camera_matrix", fmt::format("has a skew of {}: only cameras without skew (0) are "
                                        "supported",
                                        K(0, 1)));
  }
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    f.fail("camera_matrix", "must be [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  c.fx = K(0, 0);
  c.fy = K(1, 1);
  c.cx = K(0, 2);
  c.cy = K(1, 2);
  if (!(c.cx >= -0.5 && c.cx <= c.width - 0.5 && c.cy >= -0.5 && c.cy <= c.height - 0.5)) {
    f.fail("camera_matrix", fmt::format("has its principal point at ({}, {}): outside the {}x{} "
                                        "image",
                                        c.cx, c.cy, c.width, c.height));
  }

  if (f.has("distortion_model")) {
    const std::string model = f.text("distortion_model");
    if (model != "plumb_bob" && model != "rational_polynomial") {
      f.fail("distortion_model", fmt::format("is \"{}\": only plumb_bob (OpenCV's k1, k2, p1, "
                                             "p2, k3) is supported",
                                             model));
    }
  }
  const Matrix d = f.matrix("distortion_coefficients");
  const std::size_t n = d.data.size();
  if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    f.fail("distortion_coefficients",
           fmt::format("is {}x{}: must be a row or a column of 4, 5, 8, 12 or 14 numbers", d.rows,
                       d.cols));
  }
  for (std::size_t i = 5; i < n; ++i) {
    if (d.data[i] != 0) {
      f.fail("distortion_coefficients",
             fmt::format("has term {} = {}: only k1, k2, p1, p2, k3 are supported (the terms "
                         "beyond must be 0)",
                         i + 1, d.data[i]));
    }
  }
  for (std::size_t i = 0; i < 5; ++i) c.distortion[i] = i < n ? d.data[i] : 0.0;
  return c;
}

}  // namespace markerservo
