#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "markerservo/config/config.hpp"
#include "markerservo/identity/board_match.hpp"

namespace markerservo {
namespace {

constexpr double kF = 600, kCx = 320, kCy = 240;  // a pinhole camera [px]
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The default board at `T_camera_board`, as a perfect detector would report its markers
/// (candidate k is marker k): centres, outer sides and inner shapes from the projection's
/// own Jacobian, ring all of the outer colour, each marker's colour its own.
std::vector<MarkerCandidate> seen(const BoardModel& board,
                                  const Eigen::Isometry3d& T_camera_board) {
  const auto project = [&](const Eigen::Vector2d& xy) {
    const Eigen::Vector3d p = T_camera_board * Eigen::Vector3d(xy.x(), xy.y(), 0);
    return Eigen::Vector2d(kF * p.x() / p.z() + kCx, kF * p.y() / p.z() + kCy);
  };
  std::vector<MarkerCandidate> out;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d xy = board.markers[k].position;
    constexpr double h = 1e-6;
    Eigen::Matrix2d J;
    J.col(0) =
        (project(xy + Eigen::Vector2d(h, 0)) - project(xy - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) =
        (project(xy + Eigen::Vector2d(0, h)) - project(xy - Eigen::Vector2d(0, h))) / (2 * h);
    MarkerCandidate c;
    c.markers = static_cast<std::uint8_t>(1u << k);
    c.uv = project(xy);
    c.size_px = std::sqrt(J.determinant()) * board.outer_size;
    c.ring = 1.0;
    c.shape = J * board.inner_size;
    out.push_back(c);
  }
  return out;
}

/// The board `z` metres away, turned by `roll` about the optical axis and tilted by `tilt`
/// about its own x axis [rad], its centre at (`x`, `y`) [m].
Eigen::Isometry3d pose(double z = 0.6, double roll = 0, double tilt = 0, double x = 0,
                       double y = 0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() << x, y, z;
  T.linear() = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

std::vector<MarkerCandidate> alike(std::vector<MarkerCandidate> c) {
  for (MarkerCandidate& m : c) m.markers = 0x0f;
  return c;
}

/// The match's picks as the candidates' positions in `order` (which candidate index of the
/// shuffled list each picked one came from), -1 for none.
std::array<int, 4> picked(const BoardMatch& m, const std::vector<int>& order) {
  std::array<int, 4> out{-1, -1, -1, -1};
  for (std::size_t k = 0; k < 4; ++k) {
    if (m.pick[k] >= 0) out[k] = order[static_cast<std::size_t>(m.pick[k])];
  }
  return out;
}

class BoardMatch_ : public ::testing::Test {
 protected:
  BoardModel board = default_config().board;
  BoardMatcher matcher{board};
  const MarkerPrior none{};
};

using Picks = std::array<int, 4>;

// Each candidate goes to its marker, in whatever order they come, whatever the pose: the
// colours name them.
TEST_F(BoardMatch_, IdentitiesInAnyOrderAndPose) {
  std::mt19937 rng(42);
  for (const Eigen::Isometry3d& T :
       {pose(), pose(0.4, 0.3), pose(1.2, -2.0, 0.5), pose(0.8, std::numbers::pi, -0.6),
        pose(2.5, 1.0, 0.9, 0.3, -0.2)}) {
    const std::vector<MarkerCandidate> truth = seen(board, T);
    std::vector<int> order{0, 1, 2, 3};
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<MarkerCandidate> shuffled;
    for (int i : order) shuffled.push_back(truth[static_cast<std::size_t>(i)]);
    const BoardMatch m = matcher.match(shuffled, none);
    EXPECT_EQ(m.count, 4);
    EXPECT_EQ(picked(m, order), (Picks{0, 1, 2, 3}));
  }
}

// A printed board is never seen from behind: its mirror image matches no set of three or
// four markers, and two are never kept without tracking.
TEST_F(BoardMatch_, AMirroredBoardIsRejected) {
  for (const Eigen::Isometry3d& T : {pose(), pose(0.9, 0.4, 0.3)}) {
    std::vector<MarkerCandidate> c = seen(board, T);
    for (MarkerCandidate& m : c) {
      m.uv.x() = 2 * kCx - m.uv.x();
      m.shape.row(0) *= -1;
    }
    const BoardMatch m = matcher.match(c, none);
    EXPECT_EQ(m.count, 0);
    EXPECT_EQ(m.pick, (Picks{-1, -1, -1, -1}));
    for (std::size_t drop = 0; drop < 4; ++drop) {
      std::vector<MarkerCandidate> three = c;
      three.erase(three.begin() + static_cast<long>(drop));
      EXPECT_EQ(matcher.match(three, none).count, 0) << "without " << kMarkerNames[drop];
    }
  }
}

TEST_F(BoardMatch_, AMissingMarkerLeavesTheOtherThree) {
  const std::vector<MarkerCandidate> truth = seen(board, pose(0.7, 0.2, 0.4));
  for (std::size_t drop = 0; drop < 4; ++drop) {
    std::vector<MarkerCandidate> c;
    std::vector<int> order;
    for (int k = 0; k < 4; ++k) {
      if (k == static_cast<int>(drop)) continue;
      c.push_back(truth[static_cast<std::size_t>(k)]);
      order.push_back(k);
    }
    const BoardMatch m = matcher.match(c, none);
    EXPECT_EQ(m.count, 3) << "without " << kMarkerNames[drop];
    Picks want{0, 1, 2, 3};
    want[drop] = -1;
    EXPECT_EQ(picked(m, order), want) << "without " << kMarkerNames[drop];
  }
}

// Two markers cannot be checked against the board: kept only right where tracking expects
// both; one never.
TEST_F(BoardMatch_, TwoMarkersOnlyWhereTrackingExpectsThemOneNever) {
  const std::vector<MarkerCandidate> truth = seen(board, pose());
  const std::vector<MarkerCandidate> two{truth[1], truth[2]};
  EXPECT_EQ(matcher.match(two, none).count, 0);
  MarkerPrior prior;
  prior[1] = truth[1].uv + Eigen::Vector2d(2, -1);
  prior[2] = truth[2].uv + Eigen::Vector2d(2, -1);
  const BoardMatch m = matcher.match(two, prior);
  EXPECT_EQ(m.count, 2);
  EXPECT_EQ(m.pick, (Picks{-1, 0, 1, -1}));
  // Tracking expected them a marker's size and more away: not kept.
  prior[2] = truth[2].uv + Eigen::Vector2d(truth[2].size_px + 5, 0);
  EXPECT_EQ(matcher.match(two, prior).count, 0);
  MarkerPrior one;
  one[1] = truth[1].uv;
  EXPECT_EQ(matcher.match({truth[1]}, one).count, 0);
}

// Blobs from the background in the markers' colours, of any size and place, do not take a
// marker's place; nor does a look-alike of a marker beside the board.
TEST_F(BoardMatch_, ExtraCandidatesFromTheBackground) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0, 640), v(0, 480), size(5, 80), unit(0, 1);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Isometry3d T = pose(0.5 + unit(rng), 2 * unit(rng) - 1, unit(rng) - 0.5,
                                     0.2 * unit(rng) - 0.1, 0.1 * unit(rng) - 0.05);
    const std::vector<MarkerCandidate> truth = seen(board, T);
    std::vector<MarkerCandidate> c = truth;
    for (int i = 0; i < 12; ++i) {
      MarkerCandidate x;
      x.markers = static_cast<std::uint8_t>(1u << (rng() % 4));
      x.uv = {u(rng), v(rng)};
      x.size_px = size(rng);
      x.ring = unit(rng);
      const double a = 2 * std::numbers::pi * unit(rng);
      x.shape = Eigen::Rotation2Dd(a).toRotationMatrix() * (0.5 * x.size_px) *
                Eigen::Vector2d(1, 0.5 + unit(rng)).asDiagonal();
      c.push_back(x);
    }
    // A look-alike of A as large as A, two of its sizes to its left.
    MarkerCandidate look_alike = truth[0];
    look_alike.uv.x() -= 2 * truth[0].size_px;
    c.push_back(look_alike);
    std::shuffle(c.begin(), c.end(), rng);
    std::vector<int> order(c.size(), -1);  // which marker each candidate truly is
    for (std::size_t i = 0; i < c.size(); ++i) {
      for (int k = 0; k < 4; ++k) {
        if (c[i].uv == truth[static_cast<std::size_t>(k)].uv) order[i] = k;
      }
    }
    const BoardMatch m = matcher.match(c, none);
    EXPECT_EQ(m.count, 4) << "trial " << trial;
    EXPECT_EQ(picked(m, order), (Picks{0, 1, 2, 3})) << "trial " << trial;
  }
}

// Two boards in view: one whole board is picked, never a mix of the two; tracking picks the
// one it followed.
TEST_F(BoardMatch_, TwoBoardsAreNeverMixed) {
  const std::vector<MarkerCandidate> near = seen(board, pose(0.6, 0.1, 0, -0.12, 0));
  const std::vector<MarkerCandidate> far = seen(board, pose(0.9, -0.2, 0.3, 0.15, 0.05));
  std::vector<MarkerCandidate> c = near;
  c.insert(c.end(), far.begin(), far.end());
  const BoardMatch m = matcher.match(c, none);
  EXPECT_EQ(m.count, 4);
  const bool all_near =
      std::all_of(m.pick.begin(), m.pick.end(), [](int p) { return p >= 0 && p < 4; });
  const bool all_far = std::all_of(m.pick.begin(), m.pick.end(), [](int p) { return p >= 4; });
  EXPECT_TRUE(all_near || all_far)
      << m.pick[0] << " " << m.pick[1] << " " << m.pick[2] << " " << m.pick[3];
  MarkerPrior prior;
  for (std::size_t k = 0; k < 4; ++k) prior[k] = far[k].uv + Eigen::Vector2d(1.5, -0.5);
  EXPECT_EQ(matcher.match(c, prior).pick, (Picks{4, 5, 6, 7}));
  for (std::size_t k = 0; k < 4; ++k) prior[k] = near[k].uv;
  EXPECT_EQ(matcher.match(c, prior).pick, (Picks{0, 1, 2, 3}));
}

// Four markers alike in colour: the layout names them, the board nearest upright in the
// image when a half turn looks the same; tracking keeps the names through the turn.
TEST_F(BoardMatch_, IdenticalMarkersByTheLayoutAndTracking) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 16; ++trial) {
    // In whatever order the candidates come (ties would fall to the order).
    std::vector<int> order{0, 1, 2, 3};
    std::shuffle(order.begin(), order.end(), rng);
    // And measured as a detector would, with a fifth of a pixel of noise and 1 % in size: a
    // half turn of the board fits as well, so only the turn or tracking can decide.
    std::normal_distribution<double> px(0, 0.2), percent(0, 0.01);
    const auto shuffled = [&](const std::vector<MarkerCandidate>& c) {
      std::vector<MarkerCandidate> out;
      for (int i : order) {
        MarkerCandidate m = c[static_cast<std::size_t>(i)];
        m.uv += Eigen::Vector2d(px(rng), px(rng));
        m.size_px *= 1 + percent(rng);
        out.push_back(m);
      }
      return out;
    };
    const std::vector<MarkerCandidate> upright = alike(seen(board, pose(0.6, 0.3)));
    EXPECT_EQ(picked(matcher.match(shuffled(upright), none), order), (Picks{0, 1, 2, 3}))
        << "trial " << trial;
    // Turned by 0.8 pi: the image's upright reading names the markers the other way round.
    const std::vector<MarkerCandidate> turned =
        alike(seen(board, pose(0.6, 0.8 * std::numbers::pi)));
    EXPECT_EQ(picked(matcher.match(shuffled(turned), none), order), (Picks{2, 3, 0, 1}))
        << "trial " << trial;
    // Followed there by tracking (last seen a pixel or two away): A stays A. (The half
    // turn fits exactly as well: the marker nearest its prior is tried first.)
    MarkerPrior prior;
    for (std::size_t k = 0; k < 4; ++k) prior[k] = turned[k].uv + Eigen::Vector2d(-1, 2);
    EXPECT_EQ(picked(matcher.match(shuffled(turned), prior), order), (Picks{0, 1, 2, 3}))
        << "trial " << trial;
  }
}

// Points that no board pose makes: all in one place, on one line, of no size or shape.
TEST_F(BoardMatch_, DegenerateCandidatesMatchNothing) {
  const std::vector<MarkerCandidate> truth = seen(board, pose());
  std::vector<MarkerCandidate> c = truth;
  for (MarkerCandidate& m : c) m.uv = truth[0].uv;
  EXPECT_EQ(matcher.match(c, none).count, 0) << "one place";
  c = truth;
  for (std::size_t k = 0; k < 4; ++k)
    c[k].uv = Eigen::Vector2d(200 + 60.0 * static_cast<double>(k), 240);
  EXPECT_EQ(matcher.match(c, none).count, 0) << "one line";
  c = truth;
  for (MarkerCandidate& m : c) m.size_px = 0;
  EXPECT_EQ(matcher.match(c, none).count, 0) << "no size";
  c = truth;
  for (MarkerCandidate& m : c) m.shape = Eigen::Matrix2d::Zero();
  EXPECT_EQ(matcher.match(c, none).count, 0) << "no shape";
  c = truth;
  for (MarkerCandidate& m : c) m.shape.col(1) = m.shape.col(0);
  EXPECT_EQ(matcher.match(c, none).count, 0) << "a shape of a line";
  EXPECT_EQ(matcher.match({}, none).count, 0);
}

// NaN in a candidate never makes it a marker, never costs the real ones their place.
TEST_F(BoardMatch_, NaNCandidatesAreNeverPicked) {
  const std::vector<MarkerCandidate> truth = seen(board, pose(0.7, 0.2, 0.3));
  for (int field = 0; field < 3; ++field) {
    std::vector<MarkerCandidate> c = truth;
    for (std::size_t k = 0; k < 4; ++k) {
      MarkerCandidate bad = truth[k];
      if (field == 0) bad.uv.x() = kNaN;
      if (field == 1) bad.size_px = kNaN;
      if (field == 2) bad.shape(0, 0) = kNaN;
      c.insert(c.begin(), bad);  // ahead of the real ones
    }
    const BoardMatch m = matcher.match(c, none);
    EXPECT_EQ(m.pick, (Picks{4, 5, 6, 7})) << "field " << field;
    std::vector<MarkerCandidate> only_bad(c.begin(), c.begin() + 4);
    EXPECT_EQ(matcher.match(only_bad, none).count, 0) << "field " << field;
  }
}

TEST_F(BoardMatch_, FitCostOfTheTruthIsNearZeroAndOfAWrongSizeNone) {
  const std::vector<MarkerCandidate> truth = seen(board, pose(0.8, 0.5, 0.4));
  const std::optional<double> cost = matcher.fit_cost(truth, {0, 1, 2, 3});
  ASSERT_TRUE(cost.has_value());
  EXPECT_LT(*cost, 1e-3);
  EXPECT_EQ(matcher.fit_cost(truth, {0, -1, -1, -1}), 0.0);
  EXPECT_EQ(matcher.fit_cost(truth, {-1, -1, -1, -1}), 0.0);
  std::vector<MarkerCandidate> big = truth;
  big[2].size_px *= 2;
  EXPECT_FALSE(matcher.fit_cost(big, {0, 1, 2, 3}).has_value());
  EXPECT_FALSE(matcher.fit_cost(big, {-1, 1, 2, 3}).has_value());
  EXPECT_TRUE(matcher.fit_cost(big, {0, 1, -1, 3}).has_value());
  // Candidates swapped: A where B is and B where A is is the board seen from behind.
  EXPECT_FALSE(matcher.fit_cost(truth, {1, 0, 2, 3}).has_value());
}

TEST(PlaneMaps, HomographyAndAffineFromCorrespondences) {
  Eigen::Matrix3d H;
  H << 700, 30, 320, -20, 650, 240, 0.4, -0.3, 1;
  const std::array<Eigen::Vector2d, 4> xy{
      Eigen::Vector2d(-0.075, -0.044), Eigen::Vector2d(0.075, -0.044),
      Eigen::Vector2d(0.075, 0.044), Eigen::Vector2d(-0.075, 0.044)};
  std::array<Eigen::Vector2d, 4> uv;
  for (std::size_t k = 0; k < 4; ++k) uv[k] = map_point(H, xy[k]);
  const std::optional<Eigen::Matrix3d> found = homography_from_4(xy, uv);
  ASSERT_TRUE(found.has_value());
  EXPECT_NEAR((*found - H).norm() / H.norm(), 0.0, 1e-9);
  EXPECT_NEAR((map_point(*found, {0.01, 0.02}) - map_point(H, {0.01, 0.02})).norm(), 0.0, 1e-9);
  // Two board points in one place determine no map.
  std::array<Eigen::Vector2d, 4> twice = xy;
  twice[2] = twice[1];
  EXPECT_FALSE(homography_from_4(twice, uv).has_value());
  const std::array<Eigen::Vector2d, 3> xy3{xy[0], xy[1], xy[3]};
  Eigen::Matrix3d A;
  A << 600, 40, 300, -30, 610, 250, 0, 0, 1;
  const std::array<Eigen::Vector2d, 3> uv3{map_point(A, xy[0]), map_point(A, xy[1]),
                                           map_point(A, xy[3])};
  const std::optional<Eigen::Matrix3d> affine = affine_from_3(xy3, uv3);
  ASSERT_TRUE(affine.has_value());
  EXPECT_NEAR((*affine - A).norm() / A.norm(), 0.0, 1e-12);
  EXPECT_FALSE(affine_from_3({xy[0], xy[1], Eigen::Vector2d(0, -0.044)}, uv3).has_value());
  // An affine map moves no centroid off the image of the centre; a perspective one does.
  EXPECT_NEAR(perspective_bias(A, {0.02, 0.01}, 0.04).norm(), 0.0, 1e-9);
  Eigen::Matrix3d P = A;
  P.row(2) << 0, 3.0, 1;
  EXPECT_GT(perspective_bias(P, {0, 0}, 0.04).norm(), 1e-3);
}

}  // namespace
}  // namespace markerservo
