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

// A blob whose darkest band lies inside this fraction of the band radius holds its ring:
// the blob is the whole marker (MarkerFinder::refine). Chroma at half resolution, blurred
// by its upsampling, reaches over rings up to about 4 px wide: blobs of the whole marker
// up to 16 px across.
constexpr double kSwallowedRing = 0.8;
constexpr double kSwallowedBlobArea = 300.0;

// Such a ring, seen by its light: its pixels between these radii [unit-square units] that
// have less than this fraction of the inner square's luminance.
constexpr double kDarkRingFrom = 0.55;
constexpr double kDarkRingTo = 0.95;
constexpr float kDarkRingLuma = 0.5f;

// A square moving by this fraction of its side per frame may be blurred along the motion;
// its shape is then stretched along it when its variance that way exceeds the other way's
// by this factor (twice as far is stretched whatever the motion).
constexpr double kMotionBlurFraction = 0.25;
constexpr double kMotionStretch = 1.2;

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
float luminance(const Eigen::Vector3f& bgr) {
  return 0.0722f * bgr[0] + 0.7152f * bgr[1] + 0.2126f * bgr[2];
}

/// How different two linear-light colours are, from 0 (the same) to 1 (one of them black).
float colour_contrast(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  const float sum = a.norm() + b.norm();
  return sum > 1e-6f ? (a - b).norm() / sum : 0.0f;
}

/// Samples of an image around a square's image, in the square's own frame: `L` maps the
/// unit square centred on the origin to pixels around `centre`. Motion blur stretches the
/// square along the motion and smears its inner colour over the ring at both ends: a
/// stretched shape is judged by the directions across the motion only. A shape stretched
/// twice as far one way as the other is stretched whatever the motion; given the square's
/// expected `motion` [px], a shape stretched a little along it is too: a blur shorter than
/// the square widens it little, but reaches far into its thin ring.
class SquareProbe {
 public:
  SquareProbe(const cv::Mat& bgr, const ColourLut& lut, const Eigen::Vector2d& centre,
              const Eigen::Matrix2d& L, const Eigen::Vector2d& motion = Eigen::Vector2d::Zero(),
              bool paired = false, bool all_round = true)
      : bgr_(bgr), lut_(lut), centre_(centre), L_(L), paired_(paired), all_round_(all_round) {
    for (std::size_t d = 0; d < mapped_.size(); ++d) mapped_[d] = L_ * ring_directions()[d];
    // The shape's axes, in closed form for a symmetric 2 x 2 matrix.
    const Eigen::Matrix2d S = L * L.transpose();
    const double half_gap =
        std::sqrt(0.25 * (S(0, 0) - S(1, 1)) * (S(0, 0) - S(1, 1)) + S(0, 1) * S(0, 1));
    const double mean_var = 0.5 * (S(0, 0) + S(1, 1));
    const double l_major = mean_var + half_gap;
    stretched_ = l_major > 2.0 * (mean_var - half_gap);
    major_ = std::abs(S(0, 1)) > 1e-12
                 ? Eigen::Vector2d(S(0, 1), l_major - S(0, 0)).normalized()
                 : (S(0, 0) >= S(1, 1) ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1));
    if (!stretched_ &&
        motion.norm() >= kMotionBlurFraction * std::sqrt(std::abs(L.determinant()))) {
      const Eigen::Vector2d along = motion.normalized();
      const Eigen::Vector2d across(-along.y(), along.x());
      if (along.dot(S * along) > kMotionStretch * across.dot(S * across)) {
        stretched_ = true;
        major_ = along;
      }
    }
    if (stretched_) {
      for (std::size_t d = 0; d < along_.size(); ++d) {
        along_[d] = std::abs((L_ * ring_directions()[d]).normalized().dot(major_)) > 0.7;
      }
    }
  }

  /// The pixel at unit-square coordinates `q`, or nullptr outside the image.
  [[nodiscard]] const cv::Vec3b* at(const Eigen::Vector2d& q) const {
    return pixel(centre_ + L_ * q);
  }

  /// The pixel at `radius` (unit-square units) along the ring's direction d, or nullptr
  /// outside the image.
  [[nodiscard]] const cv::Vec3b* at(std::size_t d, double radius) const {
    return pixel(centre_ + radius * mapped_[d]);
  }

  /// Fraction of the ring's directions whose sample at `radius` (unit-square units) is of
  /// class `cls`; the mean linear colour of those samples into `colour` when given.
  [[nodiscard]] double ring(double radius, std::uint8_t cls, Eigen::Vector3f* colour) const {
    return scan(
        radius, radius,
        [&](const cv::Vec3b& px) { return lut_.classify(px[0], px[1], px[2]) == cls; }, colour);
  }

  /// Calls `visit` with every sample between radii `r_lo` and `r_hi` (unit-square units,
  /// half a pixel apart) in every direction of the ring.
  template <class Visit>
  void visit(double r_lo, double r_hi, Visit visit) const {
    const int n = samples_between(r_lo, r_hi);
    for (std::size_t d = 0; d < kRingSamples; ++d) {
      for (int i = 0; i < n; ++i) {
        const cv::Vec3b* px = at(d, radius(r_lo, r_hi, i, n));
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
    for (std::size_t d = 0; d < kRingSamples; ++d) {
      float least = std::numeric_limits<float>::max();
      double at_least = -1;
      for (int i = 0; i < n; ++i) {
        const double r = radius(r_lo, r_hi, i, n);
        const cv::Vec3b* px = at(d, r);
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
  /// the first accepted sample per direction into `colour` when given. A stretched shape
  /// is judged across its stretch, or all round where that says more: a square seen at a
  /// strong tilt is as stretched as a blurred one, but its ring is whole, and across the
  /// tilt it is thinnest, a pixel or two, where its samples miss it. All round, a direction
  /// counts only with the opposite one (where that is in the image) when the probe and the
  /// call are `paired`: a tilted square's ring is on both sides of it, a small blob beside a
  /// dark line (a finger's edge) has one side. (The plate beyond is not paired: a narrow
  /// margin leaves it on the board's inner side only.) Without `all_round`, a stretched
  /// shape is judged across its stretch only.
  template <class Accept>
  [[nodiscard]] double scan(double r_lo, double r_hi, Accept accept,
                            Eigen::Vector3f* colour = nullptr, bool paired = true) const {
    constexpr std::size_t kDirs = kRingSamples;
    const bool all_round = stretched_ && all_round_;
    paired = paired && paired_;
    // One pass over the directions either judgement needs: the first accepted sample of each.
    const int n = samples_between(r_lo, r_hi);
    std::array<bool, kDirs> seen{}, hit{};
    std::array<Eigen::Vector3f, kDirs> first{};
    for (std::size_t d = 0; d < kDirs; ++d) {
      if (stretched_ && along_[d] && !all_round) continue;
      for (int i = 0; i < n; ++i) {
        const cv::Vec3b* px = at(d, radius(r_lo, r_hi, i, n));
        if (px == nullptr) continue;
        seen[d] = true;
        if (!accept(*px)) continue;
        hit[d] = true;
        if (colour != nullptr) first[d] = linear_colour(*px);
        break;
      }
    }
    // Across the stretch (or all round for a shape that is not stretched), unpaired.
    const auto judge = [&](bool across_only, bool pair, Eigen::Vector3f* mean) {
      int hits = 0;
      int used = 0;
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (std::size_t d = 0; d < kDirs; ++d) {
        if (!seen[d] || (across_only && along_[d])) continue;
        ++used;
        // The opposite direction, or one beside it: a thin ring's sample may miss it there.
        const std::size_t opposite = (d + kDirs / 2) % kDirs;
        const bool both = !seen[opposite] || hit[opposite] || hit[(opposite + 1) % kDirs] ||
                          hit[(opposite + kDirs - 1) % kDirs];
        if (!hit[d] || (pair && !both)) continue;
        ++hits;
        if (mean != nullptr) sum += first[d];
      }
      if (mean != nullptr && hits > 0) *mean = sum / static_cast<float>(hits);
      return used > 0 ? static_cast<double>(hits) / used : 0.0;
    };
    const double across = judge(stretched_, false, colour);
    if (!all_round) return across;
    Eigen::Vector3f all_colour = Eigen::Vector3f::Zero();
    const double all = judge(false, paired, colour != nullptr ? &all_colour : nullptr);
    if (!(all > across)) return across;
    if (colour != nullptr) *colour = all_colour;
    return all;
  }

 private:
  /// The pixel nearest image point p, or nullptr outside the image.
  [[nodiscard]] const cv::Vec3b* pixel(const Eigen::Vector2d& p) const {
    // Rounded half away from zero, as std::lround does, without its library call: from
    // -0.5 up, x + 0.5 is positive and truncation rounds it down; below, or NaN, is outside.
    if (!(p.x() > -0.5 && p.y() > -0.5)) return nullptr;
    const auto u = static_cast<int>(std::min(p.x() + 0.5, static_cast<double>(bgr_.cols)));
    const auto v = static_cast<int>(std::min(p.y() + 0.5, static_cast<double>(bgr_.rows)));
    if (u >= bgr_.cols || v >= bgr_.rows) return nullptr;
    return &bgr_.at<cv::Vec3b>(v, u);
  }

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
  bool paired_ = false;
  bool all_round_ = true;
  std::array<bool, kRingSamples> along_{};  // directions along a stretched shape's major axis
  std::array<Eigen::Vector2d, kRingSamples> mapped_;  // L_ times each ring direction
  Eigen::Vector2d major_{1, 0};
};

}  // namespace

MarkerFinder::MarkerFinder(const BoardModel& board, const ColourLut& lut)
    : lut_(lut),
      outer_ratio_(board.outer_size / board.inner_size),
      filter_ratio_(board.filter_size > 0 ? board.filter_size / board.inner_size : 0.0) {
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSpec& m = board.markers[k];
    Kind kind{lut.class_of(m.inner),
              lut.class_of(m.outer),
              m.filter ? lut.class_of(*m.filter) : std::uint8_t{0},
              static_cast<std::uint8_t>(1u << k),
              linear_bgr(board.colour(m.outer).print),
              linear_bgr(board.plate),
              luminance(linear_bgr(board.colour(m.inner).print)),
              colour_contrast(linear_bgr(board.colour(m.inner).print),
                              linear_bgr(board.colour(m.outer).print)),
              colour_contrast(linear_bgr(board.plate), linear_bgr(board.colour(m.outer).print)) >=
                  kMinContrast,
              luminance(linear_bgr(board.colour(m.outer).print)) <
                  kDarkRingLuma * luminance(linear_bgr(board.colour(m.inner).print))};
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
  return blob.box.x < kNearEdge || blob.box.y < kNearEdge ||
         blob.box.br().x > bgr.cols - kNearEdge || blob.box.br().y > bgr.rows - kNearEdge;
}

/// Whether a square whose blob reaches the image's edge is cut by it: some pixel of the
/// image's outermost rows or columns beside it is `inner`. The sampled grid's last cell
/// lies up to a step inside the image, and blur carries a colour a pixel further, so a
/// square that ends a pixel from the edge reaches the grid's edge whole.
template <class Inner>
bool cut_by_edge(const cv::Mat& bgr, const Blob& blob, Inner inner) {
  const cv::Rect near = cv::Rect(blob.box.x - kNearEdge, blob.box.y - kNearEdge,
                                 blob.box.width + 2 * kNearEdge, blob.box.height + 2 * kNearEdge) &
                        cv::Rect(0, 0, bgr.cols, bgr.rows);
  const bool left = blob.box.x < kNearEdge, top = blob.box.y < kNearEdge;
  const bool right = blob.box.br().x > bgr.cols - kNearEdge,
             bottom = blob.box.br().y > bgr.rows - kNearEdge;
  const auto at = [&](int u, int v) { return inner(bgr.at<cv::Vec3b>(v, u)); };
  for (int u = near.x; u < near.x + near.width; ++u) {
    if ((top && at(u, 0)) || (bottom && at(u, bgr.rows - 1))) return true;
  }
  for (int v = near.y; v < near.y + near.height; ++v) {
    if ((left && at(0, v)) || (right && at(bgr.cols - 1, v))) return true;
  }
  return false;
}

// The steps of MarkerFinder::refine. Lengths in unit-square units are in the frame of the
// square's affine image (L below): the inner square spans -0.5 .. 0.5 on both axes.

// A square of side 1 has covariance I / 12: 12 * the blob's covariance is L L^T.
constexpr double kUnitSquareCovariance = 12.0;

// Least area of the blob's affine square [px^2]: below one pixel its moments say nothing.
constexpr double kMinSeedArea = 1.0;

// Largest blob area [px^2] (a square of 10 px) whose first look tries smaller radii: its
// moments can be a pixel or two off, a large fraction of its ring.
constexpr double kSmallBlobArea = 100.0;

// The first look's radius, as a fraction of the band radius, and the smaller ones a small
// blob tries next (first_ring_look says why).
constexpr double kFirstLookRadius = 0.9;
constexpr std::array<double, 2> kSmallBlobRadii{0.75, 0.6};

// Least fraction of the ring's directions in the outer colour, or outer-like, for a marker.
constexpr double kMinRing = 0.5;

// Radii [unit-square units] a far marker's thin ring is scanned between: from inside the
// inner square (half side 0.5) to the side of the default board's outer square (outer
// ratio 2, half side 1.0).
constexpr double kThinRingFrom = 0.3;
constexpr double kThinRingTo = 1.0;

// Where the inner colour is sampled [unit-square units]: a 3 x 3 grid well inside the inner
// square, clear of its blurred edge.
constexpr std::array<double, 3> kInnerSamples{-0.2, 0.0, 0.2};

// Least squared distance between the seen inner and outer linear colours: below it the
// mixing line between them has no direction.
constexpr float kMinColourGap2 = 1e-6f;

// The mix (0 outer, 1 inner) that parts the outer colour's half of the line from the inner's.
constexpr float kHalfMix = 0.5f;

// How far beyond the filter square's corner the circle that must not be of the filter colour
// lies [unit-square units]; and the fraction of it in the filter colour that means the
// "marker" sits on a wall of that colour.
constexpr double kBeyondFilter = 0.3;
constexpr double kMaxFilterBeyond = 0.75;

// Least luminance of the inner colour's print for the light it shows to be measured [0..1].
constexpr float kMinInnerPrintLuma = 0.05f;

// Floor of the plate print's brightest channel, against a division by a black plate [0..1].
constexpr float kMinPlatePrintLevel = 1e-3f;

// Radius of the circle just outside the outer square that must be on the plate, as a
// fraction of the outer square's side: 1.3 of its half side, past its sides (0.5 of the
// side) and short of its corners (0.71).
constexpr double kPlateCircle = 0.65;

// Radii [unit-square units] between which the ring's darkest pixels are looked for: from
// inside the inner square to beyond the side of the default board's outer square (1.0).
constexpr double kDarkestFrom = 0.3;
constexpr double kDarkestTo = 1.3;

// Half-height [px] of the measuring ellipse up to which every pixel is summed; a larger
// one is summed on a grid of every (half-height / this)-th pixel.
constexpr double kDenseHalfHeight = 24.0;

// Least summed inner weight [px^2]: less is no square to measure.
constexpr double kMinWeight = 0.5;

// A second pass that moved the centre less than this [px] is the last.
constexpr double kSettled = 0.25;

// Inner side [px] below which the measured ring is also scanned across its width, between
// the radii below [unit-square units]; inner side [px] from which the ring must hold the
// larger fraction of its directions.
constexpr double kThinMeasuredSide = 8.0;
constexpr double kMeasuredScanFrom = 0.55;
constexpr double kMeasuredScanTo = 1.05;
constexpr double kLargeSide = 10.0;
constexpr double kMinRingLarge = 0.6;

// Least fraction of the filter ring's directions in the filter colour at the measured size.
constexpr double kMinFilterRing = 0.6;

// Least determinant of the weights' shape [px^2] to take it for the candidate's shape.
constexpr double kMinShapeDet = 1e-9;

/// The shorter side of the parallelogram `L` maps the unit square to [px]: its image's
/// smaller standard deviation times sqrt(12). A square seen at a strong tilt is short across
/// the tilt, and its ring there is as thin as a far marker's.
double minor_side(const Eigen::Matrix2d& L) {
  const Eigen::Matrix2d S = L * L.transpose();
  const double half_gap =
      std::sqrt(0.25 * (S(0, 0) - S(1, 1)) * (S(0, 0) - S(1, 1)) + S(0, 1) * S(0, 1));
  return std::sqrt(std::max(0.0, 0.5 * (S(0, 0) + S(1, 1)) - half_gap));
}

/// The affine image of the unit square from a blob's moments: L L^T = 12 * covariance maps
/// unit-square coordinates to pixels. Nullopt for a blob too small or too thin to map.
std::optional<Eigen::Matrix2d> unit_square_map(const Blob& blob) {
  const Eigen::LLT<Eigen::Matrix2d> llt(kUnitSquareCovariance * blob.covariance);
  if (llt.info() != Eigen::Success) return std::nullopt;
  Eigen::Matrix2d L = llt.matrixL();
  if (!(std::abs(L.determinant()) > kMinSeedArea)) return std::nullopt;
  return L;
}

/// The first look at the ring around a blob: the fraction of its directions in class
/// `outer` at the band radius `ring_r`, their mean colour into `outer_colour`. A few cells
/// misplace a small blob's moments by a pixel or two, and JPEG's halved chroma bleeds its
/// colour a pixel outwards: a small blob (or a blurred one, `smaller_radii`) tries a few radii. A
/// far marker's ring (`relaxed`) is a pixel or two wide, where no circle stays inside it: any
/// sample of the outer colour on the way out counts for its direction.
double first_ring_look(const SquareProbe& probe, const ColourLut& lut, std::uint8_t outer,
                       double ring_r, bool smaller_radii, bool relaxed,
                       Eigen::Vector3f& outer_colour) {
  double first_look = probe.ring(ring_r * kFirstLookRadius, outer, &outer_colour);
  if (smaller_radii && first_look < kMinRing) {
    for (double f : kSmallBlobRadii) {
      Eigen::Vector3f colour = Eigen::Vector3f::Zero();
      const double hits = probe.ring(ring_r * f, outer, &colour);
      if (hits > first_look) {
        first_look = hits;
        outer_colour = colour;
      }
    }
  }
  if (relaxed && first_look < kMinRing) {
    first_look =
        std::max(first_look, probe.scan(kThinRingFrom, kThinRingTo, [&](const cv::Vec3b& px) {
          return lut.classify(px[0], px[1], px[2]) == outer;
        }));
  }
  return first_look;
}

/// A thin ring's mean colour is mostly its mixes with the plate and the inner square; for
/// the mixing line, its sample of class `outer` nearest the printed colour `outer_print` is
/// the better guess: into `outer_colour`, left alone when the ring has no such sample.
void nearest_to_print(const SquareProbe& probe, const ColourLut& lut, std::uint8_t outer,
                      const Eigen::Vector3f& outer_print, Eigen::Vector3f& outer_colour) {
  float nearest = std::numeric_limits<float>::max();
  probe.visit(kThinRingFrom, kThinRingTo, [&](const cv::Vec3b& px) {
    if (lut.classify(px[0], px[1], px[2]) != outer) return;
    const Eigen::Vector3f p = linear_colour(px);
    const float d2 = (p - outer_print).squaredNorm();
    if (d2 < nearest) {
      nearest = d2;
      outer_colour = p;
    }
  });
}

/// The mean linear colour of the samples of class `inner` in the middle of the square;
/// nullopt when there are none.
std::optional<Eigen::Vector3f> mean_inner_colour(const SquareProbe& probe, const ColourLut& lut,
                                                 std::uint8_t inner) {
  Eigen::Vector3f inner_colour = Eigen::Vector3f::Zero();
  int inner_n = 0;
  for (double a : kInnerSamples) {
    for (double b : kInnerSamples) {
      const cv::Vec3b* px = probe.at(Eigen::Vector2d(a, b));
      if (px == nullptr || lut.classify((*px)[0], (*px)[1], (*px)[2]) != inner) continue;
      inner_colour += linear_colour(*px);
      ++inner_n;
    }
  }
  if (inner_n == 0) return std::nullopt;
  inner_colour /= static_cast<float>(inner_n);
  return inner_colour;
}

/// The line in linear light from the ring's seen outer colour to the inner square's: the
/// optics mix the two along it, so a pixel's place on it is how much of the inner colour it
/// holds.
struct MixingLine {
  Eigen::Vector3f outer;  // the seen outer colour, linear BGR
  Eigen::Vector3f d;      // inner - outer
  float d2 = 0;           // d's squared length
  Eigen::Vector3f w;      // d / d2
  float w0 = 0;           // -outer . w

  /// Where the linear colour `p` lies along the line: 0 at the outer colour, 1 at the inner.
  [[nodiscard]] float mix(const Eigen::Vector3f& p) const { return p.dot(w) + w0; }

  /// Whether `p`, at `mix` along the line, lies near enough to it to be a mix of the two.
  [[nodiscard]] bool near(const Eigen::Vector3f& p, float mix) const {
    return (p - outer - mix * d).squaredNorm() <= kOffLine * d2;
  }

  /// Whether a pixel is a mix of the two colours that is mostly the inner one.
  [[nodiscard]] bool inner_like(const cv::Vec3b& px) const {
    const Eigen::Vector3f p = linear_colour(px);
    const float m = mix(p);
    return m > kHalfMix && near(p, m);
  }
};

/// The mixing line from `outer` to `inner`; nullopt when the two colours are the same.
std::optional<MixingLine> mixing_line(const Eigen::Vector3f& outer, const Eigen::Vector3f& inner) {
  const Eigen::Vector3f d = inner - outer;
  const float d2 = d.squaredNorm();
  if (!(d2 > kMinColourGap2)) return std::nullopt;
  const Eigen::Vector3f w = d / d2;
  return MixingLine{outer, d, d2, w, -outer.dot(w)};
}

/// Whether a pixel is outer for a small marker's ring test: of class `outer`, or (where the
/// ring is thinner than the blur, and JPEG lends it the inner colour's chroma, its pixels
/// are mixes classified as neither) on the line between the two colours, nearer the outer.
struct OuterLike {
  const ColourLut& lut;
  std::uint8_t outer;
  const MixingLine& line;

  bool operator()(const cv::Vec3b& px) const {
    if (lut.classify(px[0], px[1], px[2]) == outer) return true;
    const Eigen::Vector3f p = linear_colour(px);
    const float mix = line.mix(p);
    return mix < kHalfMix && line.near(p, mix);
  }
};

/// Fraction of a circle just outside the outer square (radius kPlateCircle of its side
/// `outer_ratio`, unit-square units) that is nearer the plate's printed colour than the
/// outer's, both under the light the inner square shows. A blob on a wall of the outer
/// colour, or in a dark room where every dark pixel passes for black, has no plate around
/// it; a plate in the shade may be dark enough for the outer colour's range, which this
/// tells apart. The circle stays on the plate (markers sit a few millimetres from its edge)
/// and crosses the square's corners on about an eighth of its length, whatever the rotation.
/// And the plate seen there must differ from the ring seen (`ring_colour`) as their prints
/// do, if by less (`min_contrast` of colour_contrast of the prints): a plate dimmed by a
/// grazing light passes for the outer colour, and a blob of noise in it has a ring and a
/// "plate" of one colour. A plate printed in the outer colour shows no such difference,
/// and none is asked of it.
double plate_fraction(const SquareProbe& probe, double outer_ratio,
                      const Eigen::Vector3f& inner_colour, const Eigen::Vector3f& ring_colour,
                      float inner_print_luma, const Eigen::Vector3f& plate_print,
                      const Eigen::Vector3f& outer_print, float min_contrast) {
  // Glare on the inner square can make it brighter than its print under the plate's
  // light; the plate is never seen brighter than white.
  const float gain = std::min(luminance(inner_colour) / inner_print_luma,
                              1.0f / std::max(plate_print.maxCoeff(), kMinPlatePrintLevel));
  const Eigen::Vector3f outer_seen = gain * outer_print;
  // A pixel nearer the plate than the outer colour is further than half their distance.
  const float half = 0.25f * (gain * plate_print - outer_seen).squaredNorm();
  Eigen::Vector3f plate_seen = Eigen::Vector3f::Zero();
  const double fraction = probe.scan(
      kPlateCircle * outer_ratio, kPlateCircle * outer_ratio,
      [&](const cv::Vec3b& px) { return (linear_colour(px) - outer_seen).squaredNorm() > half; },
      &plate_seen, false);
  if (fraction > 0 && colour_contrast(plate_seen, ring_colour) <
                          min_contrast * colour_contrast(plate_print, outer_print)) {
    return 0.0;
  }
  return fraction;
}

/// The ring test at the measured size and place (`probe`, inner side `inner_side` [px], its
/// shorter side `short_side` [px]): the fraction of the ring's directions at the band radius
/// `ring_r` of class `outer`. A small marker's ring is only a few pixels wide and its
/// samples lie within a pixel of an edge, where blur mixes the colours: a thin one (also
/// across a strong tilt), or one `blurred` by a fast motion, is scanned across its width,
/// mixes included.
double measured_ring(const SquareProbe& probe, double ring_r, std::uint8_t outer, double inner_side,
                     double short_side, bool blurred, const OuterLike& outer_like) {
  const double ring = probe.ring(ring_r, outer, nullptr);
  const double needed = inner_side >= kLargeSide ? kMinRingLarge : kMinRing;
  if ((short_side < kThinMeasuredSide || blurred) && ring < needed) {
    return std::max(ring, probe.scan(kMeasuredScanFrom, kMeasuredScanTo, outer_like));
  }
  return ring;
}

/// The weighted sums over one row of the measuring ellipse, about the old centre.
struct RowSums {
  float w = 0, u = 0, uu = 0, uv = 0;
};

/// Sums pixels u0..u1 (every `stride`-th) of a row at `dv` from the old centre: each weighs
/// by how much of the inner colour it holds, its place on `line` clamped to 0..1.
RowSums sum_row(const cv::Vec3b* row, int u0, int u1, int stride, double centre_u, float dv,
                const MixingLine& line) {
  RowSums s;
  for (int u = u0; u <= u1; u += stride) {
    const Eigen::Vector3f p = linear_colour(row[u]);
    const float mix = line.mix(p);
    // Only colours on the way from the outer to the inner colour count: the plate, a
    // finger or glare in the window are off that line, and would weigh as inner.
    if (!line.near(p, mix)) continue;
    const float a = std::clamp(mix, 0.0f, 1.0f);
    const float du = static_cast<float>(u - centre_u);
    s.w += a;
    s.u += a * static_cast<float>(u);
    s.uu += a * du * du;
    s.uv += a * du * dv;
  }
  return s;
}

/// The weighted sums over an ellipse of pixels.
struct EllipseSums {
  double w = 0, u = 0, v = 0;
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();  // weighted moments about the old centre
  int stride = 1;                                    // the grid's step [px]
};

/// The weighted sums over the ellipse `centre` + `r` L (unit circle) of `bgr`; nullopt when
/// the ellipse is degenerate.
std::optional<EllipseSums> sum_ellipse(const cv::Mat& bgr, const MixingLine& line,
                                       const Eigen::Vector2d& centre, const Eigen::Matrix2d& L,
                                       double r) {
  const Eigen::Matrix2d Q = (L * L.transpose()).inverse() / (r * r);
  const double qa = Q(0, 0), qb = Q(0, 1), qc = Q(1, 1);
  const double det_q = qa * qc - qb * qb;
  if (!(det_q > 0)) return std::nullopt;
  const double half_h = std::sqrt(qa / det_q);
  EllipseSums s;
  // A marker close to the camera covers thousands of pixels; a sparser grid of them
  // measures its centre as well, at a bounded cost.
  s.stride = std::max(1, static_cast<int>(half_h / kDenseHalfHeight));
  const int v0 = std::max(0, static_cast<int>(std::ceil(centre.y() - half_h)));
  const int v1 = std::min(bgr.rows - 1, static_cast<int>(std::floor(centre.y() + half_h)));
  for (int v = v0; v <= v1; v += s.stride) {
    const double dy = v - centre.y();
    const double disc = qb * qb * dy * dy - qa * (qc * dy * dy - 1.0);
    if (disc < 0) continue;
    const double root = std::sqrt(disc);
    const int u0 = std::max(0, static_cast<int>(std::ceil(centre.x() + (-qb * dy - root) / qa)));
    const int u1 =
        std::min(bgr.cols - 1, static_cast<int>(std::floor(centre.x() + (-qb * dy + root) / qa)));
    const float dv = static_cast<float>(v - centre.y());
    const RowSums row = sum_row(bgr.ptr<cv::Vec3b>(v), u0, u1, s.stride, centre.x(), dv, line);
    s.w += row.w;
    s.u += row.u;
    s.v += static_cast<double>(row.w) * v;
    s.second(0, 0) += row.uu;
    s.second(0, 1) += row.uv;
    s.second(1, 1) += static_cast<double>(row.w) * dv * dv;
  }
  return s;
}

/// A square's image as measured from its pixels' weights.
struct MeasuredSquare {
  Eigen::Vector2d centre;        // sub-pixel centre [px]
  Eigen::Matrix2d L;             // maps the unit square to pixels, scaled to the measured area
  Eigen::Matrix2d weighted_cov;  // the weights' covariance about the centre [px^2]
};

/// Sub-pixel centre: each pixel of an ellipse around the square (inside the ring) weighs
/// by how much of the inner colour it holds, its linear colour placed between the outer
/// and the inner colour. The optics mix colours linearly, so this centroid is the
/// centroid of the square's image and the sum of the weights its area. The classified
/// blob (`centre`, `L`) only seeds it: sampled on a grid without its mixed edge pixels, its
/// size and position are a pixel or so off, which the ellipse's margin absorbs.
/// A second pass re-centres the ellipse on the first estimate; it matters for strongly
/// tilted or blurred squares, whose blob is furthest from the truth.
/// The ellipse must end inside the ring. A blob that a colour cast widened (warm light
/// makes the white plate a dim yellow, on the line between a yellow square and its black
/// ring) would otherwise take in the plate and measure the square that much too large: the
/// ring's darkest pixels, in each direction, bound it.
std::optional<MeasuredSquare> measure_square(const cv::Mat& bgr, const SquareProbe& probe,
                                             const MixingLine& line, Eigen::Vector2d centre,
                                             Eigen::Matrix2d L, double ring_r) {
  double measure_r = ring_r;
  const auto darkest = probe.least_radius(kDarkestFrom, kDarkestTo, [&](const cv::Vec3b& px) {
    const Eigen::Vector3f p = linear_colour(px);
    const float mix = line.mix(p);
    return line.near(p, mix) ? std::max(mix, 0.0f) : -1.0f;
  });
  // The second pass, at the measured size, takes in the blurred edge again.
  if (darkest) measure_r = std::min(ring_r, *darkest);
  Eigen::Matrix2d weighted_cov = Eigen::Matrix2d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    const double r_pass = pass == 0 ? measure_r : ring_r;
    std::optional<EllipseSums> s = sum_ellipse(bgr, line, centre, L, r_pass);
    if (!s || !(s->w > kMinWeight)) return std::nullopt;
    const Eigen::Vector2d moved = Eigen::Vector2d(s->u / s->w, s->v / s->w) - centre;
    // The weights' own spread about the centroid: the shape of the square's image, blur
    // included (a blur adds its own variance along the motion, about centre as
    // much as a square of the blur's length).
    s->second(1, 0) = s->second(0, 1);
    weighted_cov = s->second / s->w - moved * moved.transpose();
    centre += moved;
    L *= std::sqrt(s->w * s->stride * s->stride / std::abs(L.determinant()));
    if (moved.norm() < kSettled && r_pass == ring_r) break;
  }
  return MeasuredSquare{centre, L, weighted_cov};
}

/// The candidate's shape from the weights rather than the classified blob, whose outline a
/// blur or a colour cast moves; scaled to the measured area, as L is.
Eigen::Matrix2d shape_from_weights(const MeasuredSquare& m) {
  const Eigen::LLT<Eigen::Matrix2d> shape(kUnitSquareCovariance * m.weighted_cov);
  if (shape.info() != Eigen::Success) return m.L;
  const Eigen::Matrix2d S = shape.matrixL();
  if (!(std::abs(S.determinant()) > kMinShapeDet)) return m.L;
  return S * std::sqrt(std::abs(m.L.determinant() / S.determinant()));
}

}  // namespace

std::vector<MarkerCandidate> MarkerFinder::find(const cv::Mat& bgr, const std::vector<Blob>& blobs,
                                                std::uint8_t wanted,
                                                const Eigen::Vector2d& motion) const {
  std::vector<MarkerCandidate> out;
  for (const Blob& blob : blobs) {
    if (std::sqrt(blob.area) < kMinInnerPx) continue;
    for (const Kind& kind : kinds_) {
      if (kind.inner != blob.cls || (kind.markers & wanted) == 0) continue;
      if (blob.touches_border && !near_image_edge(bgr, blob)) continue;  // cut by a search window
      MarkerCandidate c;
      c.markers = static_cast<std::uint8_t>(kind.markers & wanted);
      if (refine(bgr, blob, kind, motion, c)) out.push_back(c);
    }
  }
  return out;
}

bool MarkerFinder::refine(const cv::Mat& bgr, const Blob& blob, const Kind& kind,
                          const Eigen::Vector2d& motion, MarkerCandidate& c) const {
  const std::optional<Eigen::Matrix2d> L = unit_square_map(blob);
  if (!L) return false;
  bool ringed = false;
  if (refine_at(bgr, blob, *L, kind, motion, c, ringed, false)) return true;
  // A far square's ring is a pixel or two wide, and the camera's coarser colour (4:2:0
  // chroma) spreads the inner colour over it: its blob is the whole marker, and every ring
  // the tests look at lies on the plate beyond. Its darkest band says where the ring is: the
  // square is tried again at the size that puts its ring there.
  // On a plate as dark as the ring, the darkest band is everywhere.
  if (!ringed || !(blob.area < kSwallowedBlobArea) || !kind.dark_outer ||
      !kind.plate_unlike_outer) {
    return false;
  }
  const SquareProbe probe(bgr, lut_, blob.centroid, *L);
  const std::optional<double> darkest = probe.least_radius(
      kDarkestFrom, kDarkestTo, [](const cv::Vec3b& px) { return luminance(linear_colour(px)); });
  const double ring_r = band_radius(1.0, outer_ratio_);
  if (!darkest || !(*darkest < kSwallowedRing * ring_r)) return false;
  const double scale = *darkest / ring_r;
  Blob core = blob;
  core.area *= scale * scale;
  return refine_at(bgr, core, scale * *L, kind, motion, c, ringed, true);
}

bool MarkerFinder::refine_at(const cv::Mat& bgr, const Blob& blob, const Eigen::Matrix2d& L,
                             const Kind& kind, const Eigen::Vector2d& motion, MarkerCandidate& c,
                             bool& ringed, bool dark_ring) const {
  const double ring_r = band_radius(1.0, outer_ratio_);
  // The ring: most of a circle between the inner square and the outer one (in the square's
  // own affine frame, whatever its rotation) must be of the outer colour, and so for the
  // filter ring. A blob of the inner colour elsewhere has no such ring. The first look is a
  // generous one; the test at the measured size below decides. Colours are mixed in linear
  // light, the way the optics mix them (linear_colour).
  // A small blob judged all round takes a direction of its ring only with the opposite one.
  // On a plate of the outer colour the ring never thins across a tilt (the plate goes on
  // where the outer square ends) and the plate test says nothing: a stretched shape is
  // judged across its stretch only, and only a small blob's ring as a thin one, as a blob
  // in a dark room would be.
  const bool paired = blob.area < kSmallBlobArea;
  const bool tilt_tests = kind.plate_unlike_outer;
  const SquareProbe first(bgr, lut_, blob.centroid, L, motion, paired, tilt_tests);
  // A blob short across a strong tilt has a ring as thin as a small one's there.
  const bool small =
      blob.area < kSmallBlobArea || (tilt_tests && minor_side(L) < std::sqrt(kSmallBlobArea));
  const bool relaxed = small && blob.area >= kMinScannedArea;
  // A square that tracking saw move fast may be blurred: the blur widens its blob over the
  // inner part of the ring, whose first look then tries smaller radii too, and leaves its
  // ring a band of mixes of the two colours, darkest across the motion.
  const bool blurred = motion.norm() >= kMotionBlurFraction * std::sqrt(blob.area);
  Eigen::Vector3f outer_colour = Eigen::Vector3f::Zero();
  double first_look = 0;
  if (dark_ring) {
    // The ring's colour is the inner one's, its light is not: it is dark where the print is.
    const std::optional<Eigen::Vector3f> inner = mean_inner_colour(first, lut_, kind.inner);
    if (!inner) return false;
    const float dark = kDarkRingLuma * luminance(*inner);
    first_look = first.scan(
        kDarkRingFrom, kDarkRingTo,
        [&](const cv::Vec3b& px) { return luminance(linear_colour(px)) < dark; }, &outer_colour);
  } else {
    first_look =
        first_ring_look(first, lut_, kind.outer, ring_r, small || blurred, relaxed, outer_colour);
  }
  if (!(first_look > 0)) return false;
  ringed = true;
  // Only a relaxed look scans the ring again below: any other blob is judged now.
  if (!relaxed && first_look < kMinRing) return false;
  // The ring's mean colour, before a thin ring's darkest sample stands in for it: what the
  // plate beyond must differ from.
  const Eigen::Vector3f ring_colour = outer_colour;
  if (relaxed) nearest_to_print(first, lut_, kind.outer, kind.outer_print, outer_colour);
  const std::optional<Eigen::Vector3f> inner_colour = mean_inner_colour(first, lut_, kind.inner);
  if (!inner_colour) return false;
  const std::optional<MixingLine> line = mixing_line(outer_colour, *inner_colour);
  if (!line) return false;
  // The inner square and the ring differ as their prints do, if by less: noise on a grey
  // wall makes blobs of colour in rings of grey that are nearly the same colour.
  if (colour_contrast(*inner_colour, outer_colour) < kMinContrast * kind.print_contrast)
    return false;
  const OuterLike outer_like{lut_, kind.outer, *line};
  if (relaxed && first_look < kMinRing) {
    first_look = std::max(first_look, first.scan(kThinRingFrom, kThinRingTo, outer_like));
  }
  // A square cut by the image's edge has no measurable centre: a pixel on the edge that is
  // mostly of the inner colour says it is cut.
  if (blob.touches_border &&
      cut_by_edge(bgr, blob, [&](const cv::Vec3b& px) { return line->inner_like(px); })) {
    return false;
  }
  if (first_look < kMinRing) return false;
  // And the outer square ends in the plate (or, on a board with filter squares, in no more
  // of the filter colour): a blob on a wall of the outer colour has no plate around it. A
  // dim, noisy inner square (blue under the evening's warm light) classifies as a blob
  // smaller than the square, and its circle falls short of the plate, inside the ring:
  // where the blob's circle sees some plate, the circle at the measured size decides.
  const auto plate_around = [&](const SquareProbe& probe) {
    return plate_fraction(probe, outer_ratio_, *inner_colour, ring_colour, kind.inner_print_luma,
                          kind.plate_print, kind.outer_print, kMinContrast);
  };
  const bool plate_test = filter_ratio_ <= 0 && kind.inner_print_luma > kMinInnerPrintLuma;
  double plate = 1.0;
  if (filter_ratio_ > 0) {
    const double beyond = 0.5 * std::numbers::sqrt2 * filter_ratio_ + kBeyondFilter;
    if (first.ring(beyond, kind.filter, nullptr) > kMaxFilterBeyond) return false;
  } else if (plate_test) {
    plate = plate_around(first);
    if (!(plate > 0)) return false;
  }
  const std::optional<MeasuredSquare> m =
      measure_square(bgr, first, *line, blob.centroid, L, ring_r);
  if (!m) return false;
  const SquareProbe measured(bgr, lut_, m->centre, m->L, motion, paired, tilt_tests);
  if (plate_test && plate < kMinPlate && plate_around(measured) < kMinPlate) return false;
  // The same ring test at the measured size and place.
  const double inner_side = std::sqrt(std::abs(m->L.determinant()));
  c.ring = measured_ring(measured, ring_r, kind.outer, inner_side,
                         tilt_tests ? minor_side(m->L) : inner_side, blurred, outer_like);
  // A small marker's ring needs fewer directions in the outer colour. Motion blur smears
  // the inner colour over the ring along the motion: the ring then holds on the sides
  // only. The board model, not the ring, rejects what gets through.
  if (c.ring < (inner_side >= kLargeSide ? kMinRingLarge : kMinRing)) return false;
  if (kind.filter != 0 && measured.ring(band_radius(outer_ratio_, filter_ratio_), kind.filter,
                                        nullptr) < kMinFilterRing) {
    return false;
  }
  c.uv = m->centre;
  c.size_px = outer_ratio_ * std::sqrt(std::abs(m->L.determinant()));
  c.shape = shape_from_weights(*m);
  return true;
}

}  // namespace markerservo
