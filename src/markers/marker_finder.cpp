#include "markerservo/markers/marker_finder.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

namespace markerservo {
namespace {

constexpr int kRingSamples = 16;

// How far from the line between the outer and the inner colour a pixel may lie, as a
// fraction of that line's squared length, and still be a mix of the two.
constexpr float kOffLine = 0.35f * 0.35f;

// Least fraction of the circle just outside the outer square that must look like the plate.
constexpr double kMinPlate = 0.35;

// Least contrast between the seen inner and outer colours, as a fraction of their prints'.
constexpr float kMinContrast = 0.3f;

// Least blob area [px^2] whose ring is scanned across its width: a marker at 2.5 m from
// the default camera covers 28 px^2 or more; below, noise makes most of the blobs.
constexpr double kMinScannedArea = 20.0;

const std::array<Eigen::Vector2d, kRingSamples>& ring_directions() {
  static const std::array<Eigen::Vector2d, kRingSamples> dirs = [] {
    std::array<Eigen::Vector2d, kRingSamples> d;
    for (int i = 0; i < kRingSamples; ++i) {
      const double a = 2 * std::numbers::pi * (i + 0.5) / kRingSamples;
      d[static_cast<std::size_t>(i)] = {std::cos(a), std::sin(a)};
    }
    return d;
  }();
  return dirs;
}

/// Radius, in units of the inner square's side, of a circle that lies in the band between a
/// square of side `a` and a concentric square of side `b` > a, whatever their rotation.
double band_radius(double a, double b) {
  const double corner = std::numbers::sqrt2 / 2 * a;
  return corner < 0.5 * b ? 0.5 * (corner + 0.5 * b) : 0.25 * (a + b);
}

/// The linear-light colour of an sRGB pixel.
Eigen::Vector3f linear_colour(const cv::Vec3b& px) {
  const std::array<float, 256>& table = srgb_to_linear_table();
  return {table[px[0]], table[px[1]], table[px[2]]};
}

/// Relative luminance of a linear-light BGR colour (Rec. 709 weights).
float luminance(const Eigen::Vector3f& bgr) { return 0.0722f * bgr[0] + 0.7152f * bgr[1] + 0.2126f * bgr[2]; }

/// How different two linear-light colours are, from 0 (the same) to 1 (one of them black).
float colour_contrast(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float sum = a.norm() + b.norm();
  return sum > 1e-6f ? (a - b).norm() / sum : 0.0f;
}


/// Samples of an image around a square's image, in the square's own frame: `L` maps the
/// unit square centred on the origin to pixels around `centre`. Motion blur stretches the
/// square along the motion and smears its inner colour over the ring at both ends: a
/// stretched shape is judged by the directions across the motion only.
class SquareProbe {
 public:
  SquareProbe(const cv::Mat& bgr, const ColourLut& lut, const Eigen::Vector2d& centre,
              const Eigen::Matrix2d& L)
      : bgr_(bgr), lut_(lut), centre_(centre), L_(L) {
    // The shape's axes, in closed form for a symmetric 2 x 2 matrix.
    const Eigen::Matrix2d S = L * L.transpose();
    const double half_gap = std::sqrt(0.25 * (S(0, 0) - S(1, 1)) * (S(0, 0) - S(1, 1)) + S(0, 1) * S(0, 1));
    const double mean_var = 0.5 * (S(0, 0) + S(1, 1));
    const double l_major = mean_var + half_gap;
    stretched_ = l_major > 2.0 * (mean_var - half_gap);
    major_ = std::abs(S(0, 1)) > 1e-12 ? Eigen::Vector2d(S(0, 1), l_major - S(0, 0)).normalized()
             : (S(0, 0) >= S(1, 1) ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1));
  }

  /// The pixel at unit-square coordinates `q`, or nullptr outside the image.
  [[nodiscard]] const cv::Vec3b* at(const Eigen::Vector2d& q) const {
    const Eigen::Vector2d p = centre_ + L_ * q;
    const int u = static_cast<int>(std::lround(p.x()));
    const int v = static_cast<int>(std::lround(p.y()));
    if (u < 0 || v < 0 || u >= bgr_.cols || v >= bgr_.rows) return nullptr;
    return &bgr_.at<cv::Vec3b>(v, u);
  }

  /// Fraction of the ring's directions whose sample at `radius` (unit-square units) is of
  /// class `cls`; the mean linear colour of those samples into `colour` when given.
  [[nodiscard]] double ring(double radius, std::uint8_t cls, Eigen::Vector3f* colour) const {
    return scan(radius, radius, [&](const cv::Vec3b& px) {
      return lut_.classify(px[0], px[1], px[2]) == cls;
    }, colour);
  }

  /// Calls `visit` with every sample between radii `r_lo` and `r_hi` (unit-square units,
  /// half a pixel apart) in every direction of the ring.
  template <class Visit>
  void visit(double r_lo, double r_hi, Visit visit) const {
    const int n = samples_between(r_lo, r_hi);
    for (const Eigen::Vector2d& dir : ring_directions()) {
      for (int i = 0; i < n; ++i) {
        const cv::Vec3b* px = at(radius(r_lo, r_hi, i, n) * dir);
        if (px != nullptr) visit(*px);
      }
    }
  }

  /// The median, over the ring's directions, of the radius between `r_lo` and `r_hi`
  /// (unit-square units) where `value` is least; `value` < 0 marks a sample to ignore.
  /// Nullopt when no direction has a sample.
  template <class Value>
  [[nodiscard]] std::optional<double> least_radius(double r_lo, double r_hi, Value value) const {
    const int n = samples_between(r_lo, r_hi);
    std::array<double, kRingSamples> radii{};
    std::size_t found = 0;
    for (const Eigen::Vector2d& dir : ring_directions()) {
      float least = std::numeric_limits<float>::max();
      double at_least = -1;
      for (int i = 0; i < n; ++i) {
        const double r = radius(r_lo, r_hi, i, n);
        const cv::Vec3b* px = at(r * dir);
        if (px == nullptr) continue;
        const float x = value(*px);
        if (x >= 0 && x < least) {
          least = x;
          at_least = r;
        }
      }
      if (at_least >= 0) radii[found++] = at_least;
    }
    if (found == 0) return std::nullopt;
    std::nth_element(radii.begin(), radii.begin() + found / 2, radii.begin() + found);
    return radii[found / 2];
  }

  /// Fraction of the ring's directions with a sample between radii `r_lo` and `r_hi`
  /// (unit-square units, half a pixel apart) that `accept` takes, among the directions
  /// whose samples are not all outside the image; the mean linear colour of
  /// the first accepted sample per direction into `colour` when given.
  template <class Accept>
  [[nodiscard]] double scan(double r_lo, double r_hi, Accept accept,
                            Eigen::Vector3f* colour = nullptr) const {
    const int n = samples_between(r_lo, r_hi);
    int hits = 0;
    int used = 0;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (const Eigen::Vector2d& dir : ring_directions()) {
      if (stretched_ && std::abs((L_ * dir).normalized().dot(major_)) > 0.7) continue;
      bool seen = false;
      for (int i = 0; i < n; ++i) {
        const cv::Vec3b* px = at(radius(r_lo, r_hi, i, n) * dir);
        if (px == nullptr) continue;
        seen = true;
        if (!accept(*px)) continue;
        ++hits;
        if (colour != nullptr) sum += linear_colour(*px);
        break;
      }
      if (seen) ++used;
    }
    if (colour != nullptr && hits > 0) *colour = sum / static_cast<float>(hits);
    return used > 0 ? static_cast<double>(hits) / used : 0.0;
  }

 private:
  [[nodiscard]] int samples_between(double r_lo, double r_hi) const {
    const double reach = std::sqrt(std::abs(L_.determinant())) * (r_hi - r_lo);
    return std::clamp(static_cast<int>(std::ceil(reach / 0.5)) + 1, 1, 16);
  }
  static double radius(double r_lo, double r_hi, int i, int n) {
    return n == 1 ? r_lo : r_lo + (r_hi - r_lo) * i / (n - 1);
  }

  const cv::Mat& bgr_;
  const ColourLut& lut_;
  Eigen::Vector2d centre_;
  Eigen::Matrix2d L_;
  bool stretched_ = false;
  Eigen::Vector2d major_{1, 0};
};

}  // namespace

MarkerFinder::MarkerFinder(const BoardModel& board, const ColourLut& lut)
    : lut_(lut),
      outer_ratio_(board.outer_size / board.inner_size),
      filter_ratio_(board.filter_size > 0 ? board.filter_size / board.inner_size : 0.0) {
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSpec& m = board.markers[k];
    Kind kind{lut.class_of(m.inner), lut.class_of(m.outer),
              m.filter ? lut.class_of(*m.filter) : std::uint8_t{0},
              static_cast<std::uint8_t>(1u << k), linear_bgr(board.colour(m.outer).print),
              linear_bgr(board.plate), luminance(linear_bgr(board.colour(m.inner).print)),
              colour_contrast(linear_bgr(board.colour(m.inner).print),
                              linear_bgr(board.colour(m.outer).print))};
    bool merged = false;
    for (Kind& existing : kinds_) {
      if (existing.inner == kind.inner && existing.outer == kind.outer &&
          existing.filter == kind.filter) {
        existing.markers = static_cast<std::uint8_t>(existing.markers | kind.markers);
        merged = true;
      }
    }
    if (!merged) kinds_.push_back(kind);
    inner_classes_.set(kind.inner);
  }
}

namespace {

constexpr int kNearEdge = 4;  // [px]

bool near_image_edge(const cv::Mat& bgr, const Blob& blob) {
  return blob.box.x < kNearEdge || blob.box.y < kNearEdge || blob.box.br().x > bgr.cols - kNearEdge ||
         blob.box.br().y > bgr.rows - kNearEdge;
}

/// Whether a square whose blob reaches the image's edge is cut by it: some pixel of the
/// image's outermost rows or columns beside it is `inner`. The sampled grid's last cell
/// lies up to a step inside the image, and blur carries a colour a pixel further, so a
/// square that ends a pixel from the edge reaches the grid's edge whole.
template <class Inner>
bool cut_by_edge(const cv::Mat& bgr, const Blob& blob, Inner inner) {
  const cv::Rect near = cv::Rect(blob.box.x - kNearEdge, blob.box.y - kNearEdge, blob.box.width + 2 * kNearEdge,
                                 blob.box.height + 2 * kNearEdge) &
                        cv::Rect(0, 0, bgr.cols, bgr.rows);
  const bool left = blob.box.x < kNearEdge, top = blob.box.y < kNearEdge;
  const bool right = blob.box.br().x > bgr.cols - kNearEdge, bottom = blob.box.br().y > bgr.rows - kNearEdge;
  const auto at = [&](int u, int v) { return inner(bgr.at<cv::Vec3b>(v, u)); };
  for (int u = near.x; u < near.x + near.width; ++u) {
    if ((top && at(u, 0)) || (bottom && at(u, bgr.rows - 1))) return true;
  }
  for (int v = near.y; v < near.y + near.height; ++v) {
    if ((left && at(0, v)) || (right && at(bgr.cols - 1, v))) return true;
  }
  return false;
}

}  // namespace

std::vector<MarkerCandidate> MarkerFinder::find(const cv::Mat& bgr, const std::vector<Blob>& blobs,
                                                std::uint8_t wanted) const {
  std::vector<MarkerCandidate> out;
  for (const Blob& blob : blobs) {
    if (std::sqrt(blob.area) < kMinInnerPx) continue;
    for (const Kind& kind : kinds_) {
      if (kind.inner != blob.cls || (kind.markers & wanted) == 0) continue;
      if (blob.touches_border && !near_image_edge(bgr, blob)) continue;  // cut by a search window
      MarkerCandidate c;
      c.markers = static_cast<std::uint8_t>(kind.markers & wanted);
      if (refine(bgr, blob, kind, c)) out.push_back(c);
    }
  }
  return out;
}

bool MarkerFinder::refine(const cv::Mat& bgr, const Blob& blob, const Kind& kind,
                          MarkerCandidate& c) const {
  // The blob's moments give the affine image of the unit square: a square of side 1 has
  // covariance I / 12, so L L^T = 12 * covariance maps unit-square coordinates to pixels.
  const Eigen::LLT<Eigen::Matrix2d> llt(12.0 * blob.covariance);
  if (llt.info() != Eigen::Success) return false;
  Eigen::Matrix2d L = llt.matrixL();
  if (!(std::abs(L.determinant()) > 1.0)) return false;
  Eigen::Vector2d centre = blob.centroid;
  const double ring_r = band_radius(1.0, outer_ratio_);
  // Colours are mixed in linear light, the way the optics mix them (linear_colour).

  // The ring: most of a circle between the inner square and the outer one (in the square's
  // own affine frame, whatever its rotation) must be of the outer colour, and so for the
  // filter ring. A blob of the inner colour elsewhere has no such ring.
  const SquareProbe first(bgr, lut_, centre, L);
  // A few cells misplace a small blob's moments by a pixel or two, and JPEG's halved
  // chroma bleeds its colour a pixel outwards: the first look tries a few radii for it;
  // the test at the measured size below decides.
  const bool small = blob.area < 100.0;
  const bool relaxed = small && blob.area >= kMinScannedArea;
  Eigen::Vector3f outer_colour = Eigen::Vector3f::Zero();
  double first_look = first.ring(ring_r * 0.9, kind.outer, &outer_colour);
  if (small && first_look < 0.5) {
    for (double f : {0.75, 0.6}) {
      Eigen::Vector3f colour = Eigen::Vector3f::Zero();
      const double hits = first.ring(ring_r * f, kind.outer, &colour);
      if (hits > first_look) {
        first_look = hits;
        outer_colour = colour;
      }
    }
  }
  // A far marker's ring is a pixel or two wide, where no circle stays inside it: any sample
  // of the outer colour on the way out counts for its direction. (Its colour is taken
  // below, from the same samples.)
  if (relaxed && first_look < 0.5) {
    first_look = std::max(first_look, first.scan(0.3, 1.0, [&](const cv::Vec3b& px) {
      return lut_.classify(px[0], px[1], px[2]) == kind.outer;
    }));
  }
  if (!(first_look > 0)) return false;
  // A thin ring's mean colour is mostly its mixes with the plate and the inner square;
  // for the mixing line below, its sample nearest the printed colour is the better guess.
  if (relaxed) {
    float nearest = std::numeric_limits<float>::max();
    first.visit(0.3, 1.0, [&](const cv::Vec3b& px) {
      if (lut_.classify(px[0], px[1], px[2]) != kind.outer) return;
      const Eigen::Vector3f p = linear_colour(px);
      const float d2 = (p - kind.outer_print).squaredNorm();
      if (d2 < nearest) {
        nearest = d2;
        outer_colour = p;
      }
    });
  }

  // The inner colour, from a few samples in the middle of the square.
  Eigen::Vector3f inner_colour = Eigen::Vector3f::Zero();
  int inner_n = 0;
  for (double a : {-0.2, 0.0, 0.2}) {
    for (double b : {-0.2, 0.0, 0.2}) {
      const cv::Vec3b* px = first.at(Eigen::Vector2d(a, b));
      if (px == nullptr || lut_.classify((*px)[0], (*px)[1], (*px)[2]) != kind.inner) continue;
      inner_colour += linear_colour(*px);
      ++inner_n;
    }
  }
  if (inner_n == 0) return false;
  inner_colour /= static_cast<float>(inner_n);
  const Eigen::Vector3f d = inner_colour - outer_colour;
  const float d2 = d.squaredNorm();
  if (!(d2 > 1e-6f)) return false;
  // The inner square and the ring differ as their prints do, if by less: noise on a grey
  // wall makes blobs of colour in rings of grey that are nearly the same colour.
  if (colour_contrast(inner_colour, outer_colour) < kMinContrast * kind.print_contrast) return false;
  const Eigen::Vector3f w = d / d2;
  const float w0 = -outer_colour.dot(w);
  // Where the ring is thinner than the blur, and JPEG lends it the inner colour's chroma,
  // its pixels are mixes classified as neither: a pixel on the line between the two
  // colours, nearer the outer one, is outer for the ring test of a small marker.
  const auto outer_like = [&](const cv::Vec3b& px) {
    if (lut_.classify(px[0], px[1], px[2]) == kind.outer) return true;
    const Eigen::Vector3f p = linear_colour(px);
    const float mix = p.dot(w) + w0;
    return mix < 0.5f && (p - outer_colour - mix * d).squaredNorm() <= kOffLine * d2;
  };
  if (relaxed && first_look < 0.5) first_look = std::max(first_look, first.scan(0.3, 1.0, outer_like));
  // A square cut by the image's edge has no measurable centre: a pixel on the edge that is
  // mostly of the inner colour says it is cut.
  if (blob.touches_border && cut_by_edge(bgr, blob, [&](const cv::Vec3b& px) {
        const Eigen::Vector3f p = linear_colour(px);
        const float mix = p.dot(w) + w0;
        return mix > 0.5f && (p - outer_colour - mix * d).squaredNorm() <= kOffLine * d2;
      })) {
    return false;
  }
  if (first_look < 0.5) return false;
  // And the outer square ends in the plate. A blob on a wall of the outer colour, or in a
  // dark room where every dark pixel passes for black, has no plate around it. A plate in
  // the shade may be dark enough for the outer colour's range: what counts is that it is
  // nearer the plate's printed colour than the outer's, both under the light the inner
  // square shows. A circle just outside the outer square's sides stays on the plate
  // (markers sit a few millimetres from its edge) and crosses the square's corners on about
  // an eighth of its length, whatever the rotation.
  if (filter_ratio_ > 0) {
    const double beyond = 0.5 * std::numbers::sqrt2 * filter_ratio_ + 0.3;
    if (first.ring(beyond, kind.filter, nullptr) > 0.75) return false;
  } else if (kind.inner_print_luma > 0.05f) {
    // Glare on the inner square can make it brighter than its print under the plate's
    // light; the plate is never seen brighter than white.
    const float gain = std::min(luminance(inner_colour) / kind.inner_print_luma,
                                1.0f / std::max(kind.plate_print.maxCoeff(), 1e-3f));
    const Eigen::Vector3f outer_seen = gain * kind.outer_print;
    const float half = 0.25f * (gain * kind.plate_print - outer_seen).squaredNorm();
    const double plate = first.scan(0.65 * outer_ratio_, 0.65 * outer_ratio_, [&](const cv::Vec3b& px) {
      return (linear_colour(px) - outer_seen).squaredNorm() > half;
    });
    if (plate < kMinPlate) return false;
  }

  // Sub-pixel centre: each pixel of an ellipse around the square (inside the ring) weighs
  // by how much of the inner colour it holds, its linear colour placed between the outer
  // and the inner colour. The optics mix colours linearly, so this centroid is the
  // centroid of the square's image and the sum of the weights its area. The classified
  // blob only seeds it: sampled on a grid without its mixed edge pixels, its size and
  // position are a pixel or so off, which the ellipse's margin absorbs.
  // A second pass re-centres the ellipse on the first estimate; it matters for strongly
  // tilted or blurred squares, whose blob is furthest from the truth.
  // The ellipse must end inside the ring. A blob that a colour cast widened (warm light
  // makes the white plate a dim yellow, on the line between a yellow square and its black
  // ring) would otherwise take in the plate and measure the square that much too large: the
  // ring's darkest pixels, in each direction, bound it.
  double measure_r = ring_r;
  const auto darkest = first.least_radius(0.3, 1.3, [&](const cv::Vec3b& px) {
    const Eigen::Vector3f p = linear_colour(px);
    const float mix = p.dot(w) + w0;
    return (p - outer_colour - mix * d).squaredNorm() <= kOffLine * d2 ? std::max(mix, 0.0f) : -1.0f;
  });
  // The second pass, at the measured size, takes in the blurred edge again.
  if (darkest) measure_r = std::min(ring_r, *darkest);
  Eigen::Matrix2d weighted_cov = Eigen::Matrix2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    const double r_pass = pass == 0 ? measure_r : ring_r;
    const Eigen::Matrix2d Q = (L * L.transpose()).inverse() / (r_pass * r_pass);
    const double qa = Q(0, 0), qb = Q(0, 1), qc = Q(1, 1);
    const double det_q = qa * qc - qb * qb;
    if (!(det_q > 0)) return false;
    const double half_h = std::sqrt(qa / det_q);
    // A marker close to the camera covers thousands of pixels; a sparser grid of them
    // measures its centre as well, at a bounded cost.
    const int stride = std::max(1, static_cast<int>(half_h / 24.0));
    const int v0 = std::max(0, static_cast<int>(std::ceil(centre.y() - half_h)));
    const int v1 = std::min(bgr.rows - 1, static_cast<int>(std::floor(centre.y() + half_h)));
    double sw = 0, su = 0, sv = 0;
    Eigen::Matrix2d second = Eigen::Matrix2d::Zero();  // weighted moments about the old centre
    for (int v = v0; v <= v1; v += stride) {
      const double dy = v - centre.y();
      const double disc = qb * qb * dy * dy - qa * (qc * dy * dy - 1.0);
      if (disc < 0) continue;
      const double root = std::sqrt(disc);
      const int u0 = std::max(0, static_cast<int>(std::ceil(centre.x() + (-qb * dy - root) / qa)));
      const int u1 = std::min(bgr.cols - 1, static_cast<int>(std::floor(centre.x() + (-qb * dy + root) / qa)));
      const auto* row = bgr.ptr<cv::Vec3b>(v);
      const float dv = static_cast<float>(v - centre.y());
      float row_w = 0, row_u = 0, row_uu = 0, row_uv = 0;
      for (int u = u0; u <= u1; u += stride) {
        const Eigen::Vector3f p = linear_colour(row[u]);
        const float mix = p.dot(w) + w0;
        // Only colours on the way from the outer to the inner colour count: the plate, a
        // finger or glare in the window are off that line, and would weigh as inner.
        if ((p - outer_colour - mix * d).squaredNorm() > kOffLine * d2) continue;
        const float a = std::clamp(mix, 0.0f, 1.0f);
        const float du = static_cast<float>(u - centre.x());
        row_w += a;
        row_u += a * static_cast<float>(u);
        row_uu += a * du * du;
        row_uv += a * du * dv;
      }
      sw += row_w;
      su += row_u;
      sv += static_cast<double>(row_w) * v;
      second(0, 0) += row_uu;
      second(0, 1) += row_uv;
      second(1, 1) += static_cast<double>(row_w) * dv * dv;
    }
    if (!(sw > 0.5)) return false;
    const Eigen::Vector2d moved = Eigen::Vector2d(su / sw, sv / sw) - centre;
    // The weights' own spread about the centroid: the shape of the square's image, blur
    // included (a blur adds its own variance along the motion, about centre as
    // much as a square of the blur's length).
    second(1, 0) = second(0, 1);
    weighted_cov = second / sw - moved * moved.transpose();
    centre += moved;
    L *= std::sqrt(sw * stride * stride / std::abs(L.determinant()));
    if (moved.norm() < 0.25 && r_pass == ring_r) break;
  }

  // The same ring test at the measured size and place.
  // A small marker's ring is only a few pixels wide and its samples lie within a pixel of
  // an edge, where blur mixes the colours: it needs fewer of them in the outer colour, and
  // below 8 px the ring is scanned across its width, mixes included.
  const SquareProbe measured(bgr, lut_, centre, L);
  c.ring = measured.ring(ring_r, kind.outer, nullptr);
  const double inner_side = std::sqrt(std::abs(L.determinant()));
  if (inner_side < 8.0 && c.ring < 0.5) c.ring = std::max(c.ring, measured.scan(0.55, 1.05, outer_like));
  // Motion blur smears the inner colour over the ring along the motion: the ring then
  // holds on the sides only. The board model, not the ring, rejects what gets through.
  if (c.ring < (inner_side >= 10.0 ? 0.6 : 0.5)) return false;
  if (kind.filter != 0 &&
      measured.ring(band_radius(outer_ratio_, filter_ratio_), kind.filter, nullptr) < 0.6) {
    return false;
  }
  c.uv = centre;
  c.size_px = outer_ratio_ * std::sqrt(std::abs(L.determinant()));
  // The shape from the weights rather than the classified blob, whose outline a blur or a
  // colour cast moves; scaled to the measured area, as L is.
  const Eigen::LLT<Eigen::Matrix2d> shape(12.0 * weighted_cov);
  c.shape = L;
  if (shape.info() == Eigen::Success) {
    const Eigen::Matrix2d S = shape.matrixL();
    if (std::abs(S.determinant()) > 1e-9) c.shape = S * std::sqrt(std::abs(L.determinant() / S.determinant()));
  }
  return true;
}

}  // namespace markerservo
