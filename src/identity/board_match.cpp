#include "markerservo/identity/board_match.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace markerservo {

std::optional<Eigen::Matrix3d> homography_from_4(const std::array<Eigen::Vector2d, 4>& xy,
                                                 const std::array<Eigen::Vector2d, 4>& uv) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double x = xy[static_cast<std::size_t>(i)].x(), y = xy[static_cast<std::size_t>(i)].y();
    const double u = uv[static_cast<std::size_t>(i)].x(), v = uv[static_cast<std::size_t>(i)].y();
    A.row(2 * i) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * i + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * i) = u;
    b(2 * i + 1) = v;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return H;
}

std::optional<Eigen::Matrix3d> affine_from_3(const std::array<Eigen::Vector2d, 3>& xy,
                                             const std::array<Eigen::Vector2d, 3>& uv) {
  Eigen::Matrix3d X, U;
  for (int i = 0; i < 3; ++i) {
    X.col(i) << xy[static_cast<std::size_t>(i)], 1.0;
    U.col(i) << uv[static_cast<std::size_t>(i)], 1.0;
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(X);
  if (!lu.isInvertible()) return std::nullopt;
  Eigen::Matrix3d H = U * lu.inverse();
  H.row(2) << 0, 0, 1;
  return H;
}

Eigen::Vector2d map_point(const Eigen::Matrix3d& H, const Eigen::Vector2d& xy) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  return p.head<2>() / p.z();
}

Eigen::Vector2d perspective_bias(const Eigen::Matrix3d& H, const Eigen::Vector2d& xy, double side) {
  const double h = 0.5 * side;
  const std::array<Eigen::Vector2d, 4> corners{
      map_point(H, xy + Eigen::Vector2d(-h, -h)), map_point(H, xy + Eigen::Vector2d(h, -h)),
      map_point(H, xy + Eigen::Vector2d(h, h)), map_point(H, xy + Eigen::Vector2d(-h, h))};
  double area = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = corners[i];
    const Eigen::Vector2d& b = corners[(i + 1) % 4];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross;
    c += cross * (a + b);
  }
  if (std::abs(area) < 1e-12) return Eigen::Vector2d::Zero();
  return c / (3.0 * area) - map_point(H, xy);
}

namespace {

/// Jacobian of the plane map at a board point [px per m].
Eigen::Matrix2d jacobian(const Eigen::Matrix3d& H, const Eigen::Vector2d& xy) {
  const Eigen::Vector3d p = H * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  Eigen::Matrix2d J;
  for (int c = 0; c < 2; ++c) {
    J.col(c) = (H.block<2, 1>(0, c) * p.z() - p.head<2>() * H(2, c)) / (p.z() * p.z());
  }
  return J;
}

}  // namespace

BoardMatcher::BoardMatcher(const BoardModel& board) : board_(board) {}

double BoardMatcher::in_plane_angle(const std::vector<MarkerCandidate>& cands,
                                    const std::array<int, 4>& pick) const {
  // The board's x and y axes run along the image's u and v when it is upright.
  std::size_t first = 4;
  for (std::size_t k = 0; k < 4; ++k) {
    if (pick[k] < 0) continue;
    if (first == 4) {
      first = k;
      continue;
    }
    const Eigen::Vector2d b = board_.markers[k].position - board_.markers[first].position;
    const Eigen::Vector2d i = cands[static_cast<std::size_t>(pick[k])].uv -
                              cands[static_cast<std::size_t>(pick[first])].uv;
    return std::atan2(b.x() * i.y() - b.y() * i.x(), b.dot(i));
  }
  return 0.0;
}

std::optional<double> BoardMatcher::fit_cost(const std::vector<MarkerCandidate>& cands,
                                             const std::array<int, 4>& pick) const {
  std::vector<std::size_t> used;
  for (std::size_t k = 0; k < 4; ++k) {
    if (pick[k] >= 0) used.push_back(k);
  }
  const auto cand = [&](std::size_t k) -> const MarkerCandidate& {
    return cands[static_cast<std::size_t>(pick[k])];
  };
  if (used.size() <= 1) return 0.0;
  if (used.size() == 2) {
    const MarkerCandidate& a = cand(used[0]);
    const MarkerCandidate& b = cand(used[1]);
    const double mean_size = 0.5 * (a.size_px + b.size_px);
    const double seen = (a.uv - b.uv).norm() / mean_size;
    const double model =
        (board_.markers[used[0]].position - board_.markers[used[1]].position).norm() /
        board_.outer_size;
    const double size_ratio = a.size_px / b.size_px;
    // Foreshortening shortens the distance more than the sizes (they shrink on one axis only).
    if (seen > 1.4 * model || seen < 0.2 * model || size_ratio > 2.0 || size_ratio < 0.5) {
      return std::nullopt;
    }
    return std::pow(std::log(size_ratio), 2);
  }
  std::optional<Eigen::Matrix3d> H;
  if (used.size() == 4) {
    std::array<Eigen::Vector2d, 4> xy, uv;
    for (std::size_t k = 0; k < 4; ++k) {
      xy[k] = board_.markers[k].position;
      uv[k] = cand(k).uv;
    }
    H = homography_from_4(xy, uv);
  } else {
    std::array<Eigen::Vector2d, 3> xy, uv;
    for (std::size_t i = 0; i < 3; ++i) {
      xy[i] = board_.markers[used[i]].position;
      uv[i] = cand(used[i]).uv;
    }
    H = affine_from_3(xy, uv);
  }
  if (!H) return std::nullopt;
  double cost = 0;
  for (std::size_t k : used) {
    const Eigen::Vector2d& xy = board_.markers[k].position;
    const Eigen::Vector3d p = *H * Eigen::Vector3d(xy.x(), xy.y(), 1.0);
    if (p.z() <= 0) return std::nullopt;
    const Eigen::Matrix2d J = jacobian(*H, xy);
    const double det = J.determinant();
    // A board seen from its printed side keeps its orientation.
    if (!(det > 0)) return std::nullopt;
    const double expected = std::sqrt(det) * board_.outer_size;
    const double ratio = cand(k).size_px / expected;
    // The measured area does not change with blur, and the map includes the foreshortening,
    // so only occlusion, noise and the perspective an affine map misses move this ratio;
    // and the mixed pixels at a small square's edge, by a pixel or so whatever its size.
    const double slack = 3.0 / expected;
    if (ratio < 0.7 - slack || ratio > 1.45 + slack) return std::nullopt;
    cost += std::pow(std::log(ratio), 2);
    // The marker's own shape against the local map: both give the image of the inner
    // square. Compared by the eigenvalues of model^-1 * seen (1 and 1 when they agree);
    // motion blur stretches the seen shape by up to about 2.
    const Eigen::Matrix2d Jin = J * board_.inner_size;
    const Eigen::Matrix2d seen = cand(k).shape * cand(k).shape.transpose();
    const Eigen::Matrix2d model = Jin * Jin.transpose();
    const Eigen::Matrix2d rel = model.inverse() * seen;
    const double tr = rel.trace();
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - rel.determinant()));
    const double l1 = tr / 2 + disc;
    const double l2 = tr / 2 - disc;
    if (!(l2 > 0)) return std::nullopt;
    const double shape = std::max(std::abs(std::log(l1)), std::abs(std::log(l2)));
    // The same pixel or so of a far square's edge widens the shape's bounds (beside a
    // nearer one, it would let a finger's blob pass for the marker).
    const double shape_slack = expected < 12.0 ? 2.0 * std::log1p(slack) : 0.0;
    // Motion blur stretches the seen shape along the motion only: a shape whose narrow
    // axis agrees may be stretched as far again along the other (a blur as long as the
    // square is wide). Its area, checked above, does not change with blur.
    const double narrow = std::abs(std::log(l2)), wide = std::abs(std::log(l1));
    const double bound = std::log(2.5) + shape_slack;
    if (narrow > bound || wide > 2.0 * bound) return std::nullopt;
    cost += 0.5 * shape * shape;
  }
  return cost;
}

namespace {

// At most this many candidates per marker go into the search (4^4 sets at most).
constexpr std::size_t kMaxOptions = 4;

// Without an anchor to measure against, larger candidates rank first among equal rings, by
// this much per pixel of size [1/px].
constexpr double kSizeTieBreak = 1e-3;

// Against the anchor, distances shorter than the model's count this fraction of their log
// ratio: foreshortening shortens distances more than sizes.
constexpr double kShortDistanceWeight = 0.5;

// How much a full ring (1) lowers a candidate's anchor score [same units as the squared
// log ratios].
constexpr double kRingWeight = 0.1;

// Floor of a distance in marker sizes before its logarithm [1].
constexpr double kMinDistanceRatio = 1e-6;

// The cost of a set falls by this per marker: more markers first, whatever their fit.
constexpr double kMarkerReward = 1000.0;

// How far from where tracking expects it [px, beyond the marker's own size] a marker of a
// two-marker set may be.
constexpr double kPairSlack_px = 2.0;

// Weights of the board fit's cost and of the squared turn from upright [1/rad^2].
constexpr double kFitWeight = 10.0;
constexpr double kTurnWeight = 0.5;

// The cost of leaving out a marker that tracking expects: kept only if the rest is clearly
// better.
constexpr double kDroppedCost = 300.0;

// A marker that moved unlike the others by more than this many marker sizes since the
// last frame is taken for a look-alike: it costs kJumpCost, more than leaving it out.
constexpr double kMaxOddJump = 3.0;
constexpr double kJumpCost = 1500.0;

/// Candidates per marker: those with its colours, in the candidates' order.
std::array<std::vector<int>, 4> compatible(const std::vector<MarkerCandidate>& cands) {
  std::array<std::vector<int>, 4> options;
  for (std::size_t k = 0; k < 4; ++k) {
    for (std::size_t i = 0; i < cands.size(); ++i) {
      if (cands[i].markers & (1u << k)) options[k].push_back(static_cast<int>(i));
    }
  }
  return options;
}

/// The marker with the fewest candidates, but at least one; 4 when none has any.
std::size_t anchor_of(const std::array<std::vector<int>, 4>& options) {
  std::size_t anchor = 4;
  for (std::size_t k = 0; k < 4; ++k) {
    if (!options[k].empty() && (anchor == 4 || options[k].size() < options[anchor].size()))
      anchor = k;
  }
  return anchor;
}

/// How likely candidate `i` is marker `k`, lower the likelier: with a prior, its distance
/// from it; without, how well it sits where the board would put it relative to one of the
/// anchor's candidates, at the model's distance in units of marker size and of about the
/// anchor's size; without a usable anchor, its ring.
double option_score(const BoardModel& board, const std::vector<MarkerCandidate>& cands,
                    const MarkerPrior& prior, const std::array<std::vector<int>, 4>& options,
                    std::size_t anchor, std::size_t k, int i) {
  const MarkerCandidate& c = cands[static_cast<std::size_t>(i)];
  if (prior[k]) return (c.uv - *prior[k]).squaredNorm();
  if (anchor == 4 || anchor == k || options[anchor].size() > kMaxOptions)
    return -c.ring - kSizeTieBreak * c.size_px;
  const double model =
      (board.markers[k].position - board.markers[anchor].position).norm() / board.outer_size;
  double best_fit = std::numeric_limits<double>::infinity();
  for (int a : options[anchor]) {
    const MarkerCandidate& m = cands[static_cast<std::size_t>(a)];
    if (a == i) continue;
    const double mean = 0.5 * (m.size_px + c.size_px);
    const double distance =
        std::log(std::max(kMinDistanceRatio, (c.uv - m.uv).norm() / mean) / model);
    const double size = std::log(c.size_px / m.size_px);
    // Foreshortening shortens distances more than sizes: shorter is allowed more.
    best_fit = std::min(
        best_fit, std::pow(std::max(distance, kShortDistanceWeight * distance), 2) + size * size);
  }
  return best_fit - kRingWeight * c.ring;
}

/// Markers in `pick` (-1: none).
int picked(const std::array<int, 4>& pick) {
  int count = 0;
  for (int p : pick) count += p >= 0 ? 1 : 0;
  return count;
}

/// Whether every picked marker lies where tracking expects it, within its size.
bool where_tracked(const std::vector<MarkerCandidate>& cands, const std::array<int, 4>& pick,
                   const MarkerPrior& prior) {
  for (std::size_t k = 0; k < 4; ++k) {
    if (pick[k] < 0) continue;
    const MarkerCandidate& c = cands[static_cast<std::size_t>(pick[k])];
    if (!prior[k] || (c.uv - *prior[k]).norm() > c.size_px + kPairSlack_px) return false;
  }
  return true;
}

/// Adds to `cost` what tracking makes a set cost: a marker that moved unlike the others
/// since the last frame costs more than leaving it out (the board moves as a whole, a
/// look-alike does not move with it), and a tracked marker left out costs too.
void add_tracking_cost(const std::vector<MarkerCandidate>& cands, const std::array<int, 4>& pick,
                       const MarkerPrior& prior, double& cost) {
  std::array<double, 4> jx{}, jy{};
  long jumps = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    if (pick[k] < 0 || !prior[k]) continue;
    const Eigen::Vector2d jump = cands[static_cast<std::size_t>(pick[k])].uv - *prior[k];
    jx[static_cast<std::size_t>(jumps)] = jump.x();
    jy[static_cast<std::size_t>(jumps)] = jump.y();
    ++jumps;
  }
  const auto median = [jumps](std::array<double, 4> v) {
    std::nth_element(v.begin(), v.begin() + jumps / 2, v.begin() + jumps);
    return v[static_cast<std::size_t>(jumps / 2)];
  };
  const Eigen::Vector2d common =
      jumps == 0 ? Eigen::Vector2d::Zero() : Eigen::Vector2d(median(jx), median(jy));
  for (std::size_t k = 0; k < 4; ++k) {
    if (!prior[k]) continue;
    if (pick[k] < 0) {
      cost += kDroppedCost;
      continue;
    }
    const MarkerCandidate& c = cands[static_cast<std::size_t>(pick[k])];
    const double odd = (c.uv - *prior[k] - common).norm() / std::max(1.0, c.size_px);
    cost += odd > kMaxOddJump ? kJumpCost : odd * odd;
  }
}

}  // namespace

BoardMatch BoardMatcher::match(const std::vector<MarkerCandidate>& cands,
                               const MarkerPrior& prior) const {
  // Options per marker: compatible candidates, at most four, the likeliest first. With a
  // prior, the nearest to it. Without, the ones that sit where the board would put them
  // relative to the marker with the fewest candidates (the anchor). A room full of blobs of
  // one inner colour then cannot crowd the real marker out of the four. (The markers are
  // ranked in turn: once the anchor's own options are cut to four, the later markers are
  // scored against those.)
  std::array<std::vector<int>, 4> options = compatible(cands);
  const std::size_t anchor = anchor_of(options);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto score = [&](int i) {
      return option_score(board_, cands, prior, options, anchor, k, i);
    };
    std::sort(options[k].begin(), options[k].end(),
              [&](int a, int b) { return score(a) < score(b); });
    if (options[k].size() > kMaxOptions) options[k].resize(kMaxOptions);
  }

  const bool has_prior =
      std::any_of(prior.begin(), prior.end(), [](const auto& p) { return p.has_value(); });
  BoardMatch best;
  best.cost = std::numeric_limits<double>::infinity();
  std::array<int, 4> pick{-1, -1, -1, -1};
  const auto evaluate = [&]() {
    const int count = picked(pick);
    // No fit can make a set cost less than its count alone: skip what cannot win.
    if (count == 0 || -kMarkerReward * count >= best.cost) return;
    // One or two markers cannot be checked against the board: any blob pair of the right
    // colours would do, a look-alike included. The board is found with three or more; two
    // are kept only right where tracking expects both (as when the others leave the image).
    if (count < 2 || (count == 2 && !where_tracked(cands, pick, prior))) return;
    const std::optional<double> fit = fit_cost(cands, pick);
    if (!fit) return;
    double cost = -kMarkerReward * count + kFitWeight * *fit;
    // Without a prior, markers alike in colour leave the board's symmetries open (four
    // identical markers look the same turned half a turn): of those, the board nearest
    // upright in the image. Distinct colours never tie, and tracking keeps the identities
    // once found, whatever the turn.
    if (!has_prior) cost += kTurnWeight * std::pow(in_plane_angle(cands, pick), 2);
    add_tracking_cost(cands, pick, prior, cost);
    if (cost < best.cost) best = {pick, count, cost};
  };
  const auto search = [&](auto&& self, std::size_t k) -> void {
    if (k == 4) {
      evaluate();
      return;
    }
    for (int i : options[k]) {
      if (std::find(pick.begin(), pick.begin() + static_cast<long>(k), i) !=
          pick.begin() + static_cast<long>(k))
        continue;
      pick[k] = i;
      self(self, k + 1);
    }
    pick[k] = -1;
    self(self, k + 1);
  };
  search(search, 0);
  if (best.count == 0) best = BoardMatch{};
  return best;
}

}  // namespace markerservo
