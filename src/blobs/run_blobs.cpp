#include <numeric>

#include "markerservo/blobs/blob.hpp"

namespace markerservo {
namespace {

struct Run {
  int row, start, end;  // cells, end inclusive
  std::uint8_t cls;
  int parent;
};

int find_root(std::vector<Run>& runs, int i) {
  while (runs[static_cast<std::size_t>(i)].parent != i) {
    Run& r = runs[static_cast<std::size_t>(i)];
    r.parent = runs[static_cast<std::size_t>(r.parent)].parent;  // path halving
    i = r.parent;
  }
  return i;
}

struct Accumulator {
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  std::uint8_t cls = 0;
};

}  // namespace

std::vector<Blob> find_blobs(const cv::Mat& classes, cv::Point origin, int step,
                             const ClassSet& wanted, int min_cells) {
  CV_Assert(classes.type() == CV_8U && step >= 1);
  // Scratch buffers kept per thread: a frame allocates nothing once they have grown.
  thread_local std::vector<Run> runs;
  thread_local std::vector<int> slot;
  thread_local std::vector<Accumulator> acc;
  runs.clear();
  std::size_t previous_begin = 0, previous_end = 0;
  for (int j = 0; j < classes.rows; ++j) {
    const std::uint8_t* row = classes.ptr<std::uint8_t>(j);
    const std::size_t begin = runs.size();
    for (int i = 0; i < classes.cols;) {
      const std::uint8_t c = row[i];
      if (c == 0 || !wanted[c]) {
        ++i;
        continue;
      }
      int k = i + 1;
      while (k < classes.cols && row[k] == c) ++k;
      const int index = static_cast<int>(runs.size());
      runs.push_back({j, i, k - 1, c, index});
      i = k;
    }
    // Join with the runs of the row above that touch this one, diagonals included.
    std::size_t p = previous_begin;
    for (std::size_t r = begin; r < runs.size(); ++r) {
      while (p < previous_end && runs[p].end < runs[r].start - 1) ++p;
      for (std::size_t q = p; q < previous_end && runs[q].start <= runs[r].end + 1; ++q) {
        if (runs[q].cls != runs[r].cls) continue;
        const int a = find_root(runs, static_cast<int>(q));
        const int b = find_root(runs, static_cast<int>(r));
        if (a != b) runs[static_cast<std::size_t>(std::max(a, b))].parent = std::min(a, b);
      }
    }
    previous_begin = begin;
    previous_end = runs.size();
  }

  slot.assign(runs.size(), -1);
  acc.clear();
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const int root = find_root(runs, static_cast<int>(r));
    int& s = slot[static_cast<std::size_t>(root)];
    if (s < 0) {
      s = static_cast<int>(acc.size());
      acc.emplace_back();
      acc.back().cls = runs[r].cls;
    }
    Accumulator& a = acc[static_cast<std::size_t>(s)];
    const Run& run = runs[r];
    // Sums over cells i = start..end of i and i^2, in closed form.
    const double n = run.end - run.start + 1;
    const double si = n * (run.start + run.end) / 2.0;
    const auto sq = [](double m) { return m * (m + 1) * (2 * m + 1) / 6.0; };
    const double sii = sq(run.end) - sq(run.start - 1.0);
    a.n += n;
    a.sx += si;
    a.sxx += sii;
    a.sy += n * run.row;
    a.syy += n * run.row * run.row;
    a.sxy += si * run.row;
    a.x0 = std::min(a.x0, run.start);
    a.x1 = std::max(a.x1, run.end);
    a.y0 = std::min(a.y0, run.row);
    a.y1 = std::max(a.y1, run.row);
  }

  std::vector<Blob> blobs;
  const double s = step;
  for (const Accumulator& a : acc) {
    if (a.n < min_cells) continue;
    Blob b;
    b.cls = a.cls;
    b.area = a.n * s * s;
    const double mx = a.sx / a.n;
    const double my = a.sy / a.n;
    b.centroid = {origin.x + s * mx, origin.y + s * my};
    // Cell moments, scaled to pixels, plus the spread of a pixel within its cell.
    const double cell_var = (s * s - 1.0) / 12.0;
    b.covariance << s * s * (a.sxx / a.n - mx * mx) + cell_var, s * s * (a.sxy / a.n - mx * my),
        s * s * (a.sxy / a.n - mx * my), s * s * (a.syy / a.n - my * my) + cell_var;
    b.box = cv::Rect(origin.x + step * a.x0, origin.y + step * a.y0, step * (a.x1 - a.x0) + 1,
                     step * (a.y1 - a.y0) + 1);
    b.touches_border =
        a.x0 == 0 || a.y0 == 0 || a.x1 == classes.cols - 1 || a.y1 == classes.rows - 1;
    blobs.push_back(b);
  }
  return blobs;
}

}  // namespace markerservo
