#include "markerservo/servo/control_law.hpp"

#include <Eigen/Dense>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "markerservo/core/error.hpp"
#include "markerservo/servo/centre_noise.hpp"

namespace markerservo {

const char* status_name(LawStatus status) {
  switch (status) {
    case LawStatus::ok:
      return "ok";
    case LawStatus::not_armed:
      return "not_armed";
    case LawStatus::too_few_markers:
      return "too_few_markers";
    case LawStatus::singular:
      return "singular";
  }
  return "?";
}

namespace {

/// Whether every marker of `d` is found with a finite centre.
bool all_found(const Detection& d) {
  bool all = true;
  for (const MarkerObservation& m : d.markers) {
    all = all && m.status == MarkerStatus::found && m.uv.allFinite();
  }
  return all;
}

/// The per-marker median of the centres and sizes over the detections of `window` that have
/// all four markers (the last of them otherwise), and their number; none when no detection
/// has all four. The median per coordinate ignores a single outlier frame (of three or more).
std::optional<Detection> median_detection(std::span<const Detection> window, int& full_frames) {
  std::vector<const Detection*> full;
  for (const Detection& d : window) {
    if (all_found(d)) full.push_back(&d);
  }
  full_frames = static_cast<int>(full.size());
  if (full.empty()) return std::nullopt;
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  Detection m = *full.back();
  for (std::size_t i = 0; i < 4; ++i) {
    std::vector<double> u, v, size;
    for (const Detection* d : full) {
      u.push_back(d->markers[i].uv.x());
      v.push_back(d->markers[i].uv.y());
      size.push_back(d->markers[i].size_px);
    }
    m.markers[i].uv = {median(u), median(v)};
    m.markers[i].size_px = median(size);
  }
  return m;
}

}  // namespace

bool ControlLaw::arm_over(std::span<const Detection> window) {
  int full = 0;
  const std::optional<Detection> m = median_detection(window, full);
  return m && arm(*m);
}

namespace {

LawResult fail(LawStatus status, int points = 0) {
  LawResult r;
  r.status = status;
  r.points = points;
  return r;
}

/// Planar-pose solutions fitting the centres within this of the best fit are taken as equally
/// good: about twice the centres' RMS error in the evening footage [px].
constexpr double kAmbiguityPx = 0.3;

/// A planar-pose solution and its RMS reprojection error [px].
struct Candidate {
  Eigen::Isometry3d T;
  double error = 0;
};

/// The board's pose fitted to four marker centres (OpenCV's IPPE, both mirror solutions, each
/// refined by least squares): the pose law's start, and every law's measure of the centres'
/// noise.
class PlanarFit {
 public:
  PlanarFit(const CameraModel& camera, const BoardModel& board)
      : K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1),
        distortion(camera.distortion.begin(), camera.distortion.end()),
        points(board.marker_points()) {}

  /// The RMS reprojection error of the pose (rvec, tvec) over the given points [px].
  double rms_error(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                   const cv::Mat& rvec, const cv::Mat& tvec) const {
    std::vector<cv::Point2d> projected;
    cv::projectPoints(object, rvec, tvec, K, distortion, projected);
    double sum = 0;
    for (std::size_t k = 0; k < image.size(); ++k) {
      const cv::Point2d d = projected[k] - image[k];
      sum += d.dot(d);
    }
    return std::sqrt(sum / static_cast<double>(image.size()));
  }

  /// The four markers' board points and their centres in `d`, A..D.
  void all_four(const Detection& d, std::vector<cv::Point3d>& object,
                std::vector<cv::Point2d>& image) const {
    for (int i = 0; i < 4; ++i) {
      object.emplace_back(points[i].x(), points[i].y(), points[i].z());
      image.emplace_back(d.markers[i].uv.x(), d.markers[i].uv.y());
    }
  }

  /// IPPE's closed-form solutions for the four points (at most two), with each one's RMS
  /// reprojection error [px]; returns how many. May throw cv::Exception.
  int ippe(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
           std::vector<cv::Mat>& rvecs, std::vector<cv::Mat>& tvecs, cv::Mat& reprojection) const {
    return cv::solvePnPGeneric(object, image, K, distortion, rvecs, tvecs, false, cv::SOLVEPNP_IPPE,
                               cv::noArray(), cv::noArray(), reprojection);
  }

  /// Both IPPE solutions of a detection with four markers that fit within kAmbiguityPx of the
  /// best, best first; none when OpenCV finds none.
  std::vector<Candidate> solutions(const Detection& d) const {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    all_four(d, object, image);
    std::vector<Candidate> out;
    try {
      std::vector<cv::Mat> rvecs, tvecs;
      cv::Mat reprojection;
      const int found = ippe(object, image, rvecs, tvecs, reprojection);
      for (int k = 0; k < found; ++k) {
        // Refined as every tracked frame is (from the last pose): IPPE's closed form and the
        // least-squares fit differ along the weakly seen tilt by some 0.03 rad, which an armed
        // pose left unrefined keeps as an offset.
        cv::Mat rk = rvecs[k].clone(), tk = tvecs[k].clone();
        if (!cv::solvePnP(object, image, K, distortion, rk, tk, true, cv::SOLVEPNP_ITERATIVE)) {
          continue;
        }
        Eigen::Vector3d r, t;
        cv::cv2eigen(cv::Mat(rk.reshape(1, 3)), r);
        cv::cv2eigen(cv::Mat(tk.reshape(1, 3)), t);
        if (!r.allFinite() || !t.allFinite() || !(t.z() > 0)) continue;
        Candidate c;
        c.T = Eigen::Isometry3d::Identity();
        c.T.linear() = exp_so3(r);
        c.T.translation() = t;
        c.error = rms_error(object, image, rk, tk);
        out.push_back(c);
      }
    } catch (const cv::Exception&) {
      return {};
    }
    std::sort(out.begin(), out.end(),
              [](const Candidate& a, const Candidate& b) { return a.error < b.error; });
    while (!out.empty() && !(out.back().error <= out.front().error + kAmbiguityPx)) out.pop_back();
    return out;
  }

  /// The residual sum of squares of the least-squares fit to a detection with all four
  /// markers found, refined from the IPPE solution that fits best [px^2]; NaN otherwise (for
  /// CentreNoise::add, which ignores it). One refinement, not both solutions' as in
  /// solutions(): it is most of a law's time per frame.
  double residual_ss(const Detection& d) const {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    if (!all_found(d)) return nan;
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    all_four(d, object, image);
    try {
      std::vector<cv::Mat> rvecs, tvecs;
      cv::Mat reprojection;
      const int found = ippe(object, image, rvecs, tvecs, reprojection);
      if (found < 1) return nan;
      int best = 0;
      for (int k = 1; k < found; ++k) {
        if (reprojection.at<double>(k) < reprojection.at<double>(best)) best = k;
      }
      cv::Mat r = rvecs[best].clone(), t = tvecs[best].clone();
      if (!cv::solvePnP(object, image, K, distortion, r, t, true, cv::SOLVEPNP_ITERATIVE)) {
        return nan;
      }
      const double e = rms_error(object, image, r, t);
      return 4 * e * e;
    } catch (const cv::Exception&) {
      return nan;
    }
  }

  cv::Matx33d K;
  std::vector<double> distortion;
  std::array<Eigen::Vector3d, 4> points;
};

/// What every feature-based law shares: the armed features s*, their depths and the armed
/// board centre; the centres' noise, measured from a planar pose fit's residuals as the pose
/// law measures it; and each axis's standard deviation from that noise, carried through the
/// law itself.
class FeatureLaw : public ControlLaw {
 public:
  FeatureLaw(const ServoSettings& servo, const CameraModel& camera, const BoardModel& board)
      : camera_(camera),
        board_(board),
        depth_(servo.depth),
        constant_depth_(servo.constant_depth),
        noise_floor_px_(servo.noise_px),
        fit_(camera, board) {}

  bool arm(const Detection& detection) override {
    noise_.add(fit_.residual_ss(detection));
    if (!arm_at(detection)) return false;
    armed_frames_ = 1;
    return true;
  }

  bool arm_over(std::span<const Detection> window) override {
    for (const Detection& d : window) noise_.add(fit_.residual_ss(d));
    int full = 0;
    const std::optional<Detection> m = median_detection(window, full);
    if (!m || !arm_at(*m)) return false;
    armed_frames_ = full;
    return true;
  }

  LawResult displacement(const Detection& detection) final {
    // The centres' noise is measured before arming too, so the first commands have it.
    noise_.add(fit_.residual_ss(detection));
    LawResult r = solve(detection);
    if (r.status != LawStatus::ok) return r;
    r.noise_px = noise_px();
    r.sigma = spread(detection, r.noise_px);
    return r;
  }

  void disarm() override { armed_ = false; }
  [[nodiscard]] bool armed() const override { return armed_; }

 protected:
  /// The law's displacement for one frame, without its noise.
  [[nodiscard]] virtual LawResult solve(const Detection& detection) const = 0;

  [[nodiscard]] PointFeatures features(const Detection& d) const {
    return make_features(d, camera_, board_, depth_, constant_depth_);
  }

  /// Markers measured now and at arming, in order A..D; returns their number.
  int shared_ids(const PointFeatures& current, std::array<int, 4>& ids) const {
    int n = 0;
    for (int i = 0; i < 4; ++i) {
      if (current.shared(desired_, i)) ids[n++] = i;
    }
    return n;
  }

  CameraModel camera_;
  BoardModel board_;
  DepthMode depth_;
  double constant_depth_;
  bool armed_ = false;
  PointFeatures desired_;
  Detection armed_detection_;
  Eigen::Vector3d c_star_ = Eigen::Vector3d::Zero();  // armed board centre, camera frame [m]

 private:
  bool arm_at(const Detection& detection) {
    const PointFeatures f = features(detection);
    Eigen::Vector3d centre;
    if (f.count() < 4 || !board_centre(f, board_, centre)) return false;
    desired_ = f;
    armed_detection_ = detection;
    c_star_ = centre;
    armed_ = true;
    rest_noise_ = std::numeric_limits<double>::quiet_NaN();  // the spread at rest is taken anew
    return true;
  }

  /// The centres' noise the zones assume: the measured one, never below servo.noise_px [px].
  double noise_px() const { return std::max(noise_floor_px_, noise_.sigma().value_or(0.0)); }

  /// Per displacement axis, the standard deviation that centres' noise of `noise` [px] gives
  /// the law's answer [m, rad]: its spread at rest with the markers measured in `d`, which is
  /// what a zone tells motion from (the zones start from rest). The armed features' own
  /// noise, the median of N frames, adds pi / (2 N) of the variance. Kept per set of markers
  /// and taken again when the noise moves by 5 % or the law is armed again, so a frame costs
  /// no more than its own answer.
  Vector6d spread(const Detection& d, double noise) {
    if (!(std::abs(noise - rest_noise_) <= 0.05 * noise)) {
      rest_noise_ = noise;
      for (std::optional<Vector6d>& r : rest_spread_) r.reset();
    }
    unsigned mask = 0;
    for (unsigned i = 0; i < 4; ++i) {
      const MarkerObservation& m = d.markers[i];
      if (m.status == MarkerStatus::found && m.uv.allFinite()) mask |= 1u << i;
    }
    std::optional<Vector6d>& r = rest_spread_[mask];
    if (!r) {
      const double armed = std::sqrt(1.0 + std::numbers::pi / (2.0 * std::max(1, armed_frames_)));
      r = spread_at_rest(armed * noise, mask);
    }
    return *r;
  }

  /// The RMS answer over kRestDraws fixed draws of Gaussian noise of `noise` [px] on the armed
  /// centres of `markers` (bit i for marker i; the others left out): what a still board gives. A
  /// law that is not linear in the centres answers noise at rest unlike it answers at a displaced
  /// frame (the geometric law's tilt is a square root of the sides' shortening: steep at rest, flat
  /// where noise alone has shortened a side), and a zone from the slope at such a frame would start
  /// on noise.
  Vector6d spread_at_rest(double noise, unsigned markers) const {
    constexpr int kRestDraws = 128;
    if (!(noise > 0)) return Vector6d::Zero();
    std::mt19937 rng(1);  // the same draws every time: the zones do not flicker with them
    std::normal_distribution<double> gauss(0.0, noise);
    Vector6d sum2 = Vector6d::Zero();
    int n = 0;
    for (int k = 0; k < kRestDraws; ++k) {
      Detection moved = armed_detection_;
      for (unsigned i = 0; i < 4; ++i) {
        MarkerObservation& m = moved.markers[i];
        m.uv += Eigen::Vector2d(gauss(rng), gauss(rng));
        if ((markers & (1u << i)) == 0) m.status = MarkerStatus::missing;
      }
      const LawResult r = solve(moved);
      if (r.status != LawStatus::ok) continue;
      sum2 += r.displacement.cwiseAbs2();
      ++n;
    }
    if (n == 0) return Vector6d::Constant(std::numeric_limits<double>::infinity());
    return (sum2 / n).cwiseSqrt();
  }

  double noise_floor_px_ = 0;  // servo.noise_px [px]
  PlanarFit fit_;
  CentreNoise noise_;     // kept across arming: it belongs to the camera and the light
  int armed_frames_ = 1;  // frames the armed features are the median of
  // The spread at rest and the noise it is for (recomputed when the noise changes by 5 %).
  double rest_noise_ = std::numeric_limits<double>::quiet_NaN();
  std::array<std::optional<Vector6d>, 16> rest_spread_;  // per set of measured markers
};

/// The thesis's chapter 5.4.2: a 6x6 solve of eq. 4.5 per triangle of markers, the median
/// of the solutions per axis.
class TrianglesLaw final : public FeatureLaw {
 public:
  TrianglesLaw(const ServoSettings& servo, const CameraModel& camera, const BoardModel& board)
      : FeatureLaw(servo, camera, board), at_(servo.interaction) {}

  LawResult solve(const Detection& detection) const override {
    if (!armed_) return fail(LawStatus::not_armed);
    const PointFeatures current = features(detection);
    std::array<int, 4> ids{};
    const int n = shared_ids(current, ids);
    if (n < 3) return fail(LawStatus::too_few_markers, n);

    // Four markers: ABC, ABD, ACD, BCD. Three: the three cyclic orders of the triangle, as
    // the thesis did (they permute the rows of one system, so they agree).
    std::vector<std::array<int, 3>> triangles;
    if (n == 4) {
      triangles = {{ids[0], ids[1], ids[2]},
                   {ids[0], ids[1], ids[3]},
                   {ids[0], ids[2], ids[3]},
                   {ids[1], ids[2], ids[3]}};
    } else {
      triangles = {{ids[0], ids[1], ids[2]}, {ids[1], ids[2], ids[0]}, {ids[2], ids[0], ids[1]}};
    }
    std::vector<Vector6d> solutions;
    Eigen::MatrixXd L;
    Eigen::VectorXd e;
    for (const auto& t : triangles) {
      stack_interaction(current, desired_, t.data(), 3, at_, L, e);
      const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(L);
      if (!lu.isInvertible() || lu.rcond() < 1e-9) continue;
      const Vector6d v_c = -lu.solve(e);
      if (v_c.allFinite()) solutions.push_back(twist_about(v_c, c_star_));
    }
    if (solutions.empty()) return fail(LawStatus::singular, n);
    LawResult r;
    r.status = LawStatus::ok;
    r.points = n;
    std::vector<double> axis(solutions.size());
    for (int k = 0; k < 6; ++k) {
      for (std::size_t j = 0; j < solutions.size(); ++j) axis[j] = solutions[j][k];
      std::sort(axis.begin(), axis.end());
      const std::size_t m = axis.size();
      r.displacement[k] = m % 2 == 1 ? axis[m / 2] : 0.5 * (axis[m / 2 - 1] + axis[m / 2]);
    }
    return r;
  }

 private:
  InteractionAt at_;
};

/// Eq. 4.5 over every visible point with a damped pseudo-inverse: the damping rises smoothly
/// from zero as the smallest singular value falls below a threshold, so a near-singular
/// layout gives a small command instead of a huge one.
class LeastSquaresLaw final : public FeatureLaw {
 public:
  LeastSquaresLaw(const ServoSettings& servo, const CameraModel& camera, const BoardModel& board)
      : FeatureLaw(servo, camera, board), at_(servo.interaction) {}

  LawResult solve(const Detection& detection) const override {
    if (!armed_) return fail(LawStatus::not_armed);
    const PointFeatures current = features(detection);
    std::array<int, 4> ids{};
    const int n = shared_ids(current, ids);
    if (n < 3) return fail(LawStatus::too_few_markers, n);
    Eigen::MatrixXd L;
    Eigen::VectorXd e;
    stack_interaction(current, desired_, ids.data(), n, at_, L, e);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(L, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd& sigma = svd.singularValues();
    // Threshold relative to the largest singular value.
    const double eps = 1e-3 * sigma[0];
    const double s_min = sigma[sigma.size() - 1];
    const double lambda2 = s_min < eps ? (1 - (s_min / eps) * (s_min / eps)) * eps * eps : 0.0;
    if (!(sigma[0] > 0)) return fail(LawStatus::singular, n);
    Eigen::VectorXd inv(sigma.size());
    for (int k = 0; k < sigma.size(); ++k) inv[k] = sigma[k] / (sigma[k] * sigma[k] + lambda2);
    const Vector6d v_c = -(svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * e);
    if (!v_c.allFinite()) return fail(LawStatus::singular, n);
    LawResult r;
    r.status = LawStatus::ok;
    r.points = n;
    r.displacement = twist_about(v_c, c_star_);
    return r;
  }

 private:
  InteractionAt at_;
};

/// The board pose by PnP on the marker centres and the board model, and the displacement
/// between the armed and the current pose (board_displacement).
class PoseLaw final : public ControlLaw {
 public:
  PoseLaw(const ServoSettings& servo, const CameraModel& camera, const BoardModel& board)
      : fit_(camera, board), camera_(camera), noise_floor_px_(servo.noise_px) {}

  bool arm(const Detection& detection) override {
    if (measured(detection) < 4) return false;
    Eigen::Isometry3d T;
    if (!solve(detection, nullptr, T)) return false;
    noise_.add(residual_ss(detection, T));
    T_armed_ = T;
    T_last_ = T;
    armed_frames_ = 1;
    armed_ = tracked_ = true;
    return true;
  }

  bool arm_over(std::span<const Detection> window) override {
    // Every frame's planar-pose solutions that fit within kAmbiguityPx of its best.
    std::vector<std::vector<Candidate>> frames;
    for (const Detection& d : window) {
      if (measured(d) < 4) continue;
      std::vector<Candidate> c = fit_.solutions(d);
      if (c.empty()) continue;
      noise_.add(4 * c.front().error * c.front().error);  // the best fit's residual
      frames.push_back(std::move(c));
    }
    if (frames.empty()) return false;
    // One chain per solution of the first frame, each frame taking the solution nearest the
    // chain's previous one: a chain stays on one of the two mirror branches.
    std::vector<Chain> chains;
    for (const Candidate& seed : frames.front()) {
      Chain chain{{seed.T}, seed.error, 0.0};
      for (std::size_t k = 1; k < frames.size(); ++k) {
        const Candidate* next = &frames[k].front();
        for (const Candidate& c : frames[k]) {
          if (rotation_angle(c.T, chain.poses.back()) <
              rotation_angle(next->T, chain.poses.back())) {
            next = &c;
          }
        }
        chain.steps += rotation_angle(next->T, chain.poses.back());
        chain.error += next->error;
        chain.poses.push_back(next->T);
      }
      chain.error /= static_cast<double>(frames.size());
      chains.push_back(std::move(chain));
    }
    // The branch: nearest the last pose when re-arming while tracking; else the one that fits
    // best on average, and among those within kAmbiguityPx the one facing the camera most.
    const double best_error =
        std::min_element(chains.begin(), chains.end(), [](const Chain& a, const Chain& b) {
          return a.error < b.error;
        })->error;
    const Chain* chosen = nullptr;
    double chosen_score = std::numeric_limits<double>::infinity();
    for (const Chain& c : chains) {
      if (!(c.error <= best_error + kAmbiguityPx)) continue;
      const double score = tracked_
                               ? rotation_angle(c.poses.front(), T_last_)
                               : std::acos(std::clamp(c.poses.front().linear()(2, 2), -1.0, 1.0));
      if (score < chosen_score) {
        chosen_score = score;
        chosen = &c;
      }
    }
    if (chosen == nullptr) return false;
    const std::optional<Eigen::Isometry3d> T = robust_mean_pose(chosen->poses);
    if (!T) return false;
    T_armed_ = *T;
    T_last_ = *T;
    armed_frames_ = static_cast<int>(chosen->poses.size());
    armed_ = tracked_ = true;
    return true;
  }

  LawResult displacement(const Detection& detection) override {
    const int n = measured(detection);
    if (!armed_) {
      // The centres' noise is measured before arming too, so the first commands have it.
      Eigen::Isometry3d T;
      if (n == 4 && solve(detection, nullptr, T)) noise_.add(residual_ss(detection, T));
      return fail(LawStatus::not_armed);
    }
    if (n < 3) return fail(LawStatus::too_few_markers, n);
    Eigen::Isometry3d T;
    if (!solve(detection, &T_last_, T)) return fail(LawStatus::singular, n);
    T_last_ = T;
    if (n == 4) noise_.add(residual_ss(detection, T));
    LawResult r;
    r.status = LawStatus::ok;
    r.points = n;
    r.displacement = board_displacement(T_armed_, T);
    r.sigma = sigma(detection, T);
    r.noise_px = noise_px();
    return r;
  }

  void disarm() override { armed_ = false; }  // the last pose stays, for re-arming
  [[nodiscard]] bool armed() const override { return armed_; }

 private:
  /// The poses of one branch over the arming window, their mean error [px] and the sum of
  /// their frame-to-frame turns [rad].
  struct Chain {
    std::vector<Eigen::Isometry3d> poses;
    double error = 0;
    double steps = 0;
  };

  static double rotation_angle(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return log_so3(a.linear() * b.linear().transpose()).norm();
  }

  /// The sum of squares of the found markers' reprojection errors for the pose T [px^2].
  double residual_ss(const Detection& d, const Eigen::Isometry3d& T) const {
    double sum = 0;
    for (int i = 0; i < 4; ++i) {
      const MarkerObservation& m = d.markers[i];
      if (m.status != MarkerStatus::found || !m.uv.allFinite()) continue;
      sum += (camera_.project(T * fit_.points[i]) - m.uv).squaredNorm();
    }
    return sum;
  }

  /// The centres' noise the zones assume: the measured one, never below servo.noise_px (nor,
  /// before enough frames are measured, other than it) [px].
  double noise_px() const { return std::max(noise_floor_px_, noise_.sigma().value_or(0.0)); }

  /// Per displacement axis, the standard deviation that the centres' noise (noise_px()) gives
  /// the pose at T (first-order, from the Jacobian of the measured markers' projections by the
  /// displacement), times sqrt(1 + 1 / armed frames) for the armed pose's own noise [m, rad].
  Vector6d sigma(const Detection& d, const Eigen::Isometry3d& T) const {
    std::vector<int> ids;
    for (int i = 0; i < 4; ++i) {
      if (d.markers[i].status == MarkerStatus::found && d.markers[i].uv.allFinite())
        ids.push_back(i);
    }
    const auto project = [&](const Eigen::Isometry3d& P) {
      Eigen::VectorXd uv(2 * static_cast<int>(ids.size()));
      for (std::size_t k = 0; k < ids.size(); ++k) {
        uv.segment<2>(2 * static_cast<int>(k)) = camera_.project(P * fit_.points[ids[k]]);
      }
      return uv;
    };
    const Eigen::VectorXd base = project(T);
    Eigen::MatrixXd J(base.size(), 6);
    for (int a = 0; a < 6; ++a) {
      constexpr double h = 1e-6;  // [m, rad]
      Vector6d e = Vector6d::Zero();
      e[a] = h;
      J.col(a) = (project(apply_displacement(T, e)) - base) / h;
    }
    const Eigen::Matrix<double, 6, 6> JtJ = J.transpose() * J;
    const Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(JtJ);
    // Three markers leave the pose barely determined: a singular JtJ reads as large noise.
    if (svd.singularValues()(5) < 1e-9 * svd.singularValues()(0)) {
      return Vector6d::Constant(std::numeric_limits<double>::infinity());
    }
    const Eigen::Matrix<double, 6, 6> cov = JtJ.inverse();
    const double armed = 1.0 + 1.0 / std::max(1, armed_frames_);
    const double noise = noise_px();
    return (noise * noise * armed * cov.diagonal()).cwiseSqrt();
  }

  /// Found markers with finite centres.
  static int measured(const Detection& d) {
    int n = 0;
    for (const MarkerObservation& m : d.markers) {
      n += m.status == MarkerStatus::found && m.uv.allFinite() ? 1 : 0;
    }
    return n;
  }

  /// OpenCV reports degenerate input by exception; here it is a frame without a pose.
  bool solve(const Detection& d, const Eigen::Isometry3d* guess, Eigen::Isometry3d& T) const {
    try {
      return solve_pnp(d, guess, T);
    } catch (const cv::Exception&) {
      return false;
    }
  }

  bool solve_pnp(const Detection& d, const Eigen::Isometry3d* guess, Eigen::Isometry3d& T) const {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (int i = 0; i < 4; ++i) {
      const MarkerObservation& m = d.markers[i];
      if (m.status != MarkerStatus::found || !m.uv.allFinite()) continue;
      object.emplace_back(fit_.points[i].x(), fit_.points[i].y(), fit_.points[i].z());
      image.emplace_back(m.uv.x(), m.uv.y());
    }
    if (object.size() < 3) return false;
    cv::Mat rvec, tvec;
    if (object.size() == 4) {
      // A planar target: IPPE gives both mirror solutions. Near fronto-parallel they fit the
      // centres almost equally well (within the noise), and taking the best fit lets noise
      // flip the tilt by several degrees from one frame to the next. Among the solutions
      // that fit within kAmbiguityPx of the best (and a refinement from the last pose), take
      // the one nearest the last pose; with no last pose (arming), the one facing the camera
      // most, as an operator arming holds the board.
      std::vector<cv::Mat> rvecs, tvecs;
      cv::Mat reprojection;
      const int found =
          cv::solvePnPGeneric(object, image, fit_.K, fit_.distortion, rvecs, tvecs, false,
                              cv::SOLVEPNP_IPPE, cv::noArray(), cv::noArray(), reprojection);
      if (found < 1) return false;
      // Each closed-form solution refined by least squares: IPPE's own differs from the
      // least-squares fit along the weakly seen tilt by several times the fit's noise, and
      // the noise-aware zones assume the least-squares fit's covariance.
      std::vector<double> errors;
      for (int k = 0; k < found; ++k) {
        cv::Mat r = rvecs[k].clone(), t = tvecs[k].clone();
        if (cv::solvePnP(object, image, fit_.K, fit_.distortion, r, t, true,
                         cv::SOLVEPNP_ITERATIVE)) {
          rvecs[k] = r;
          tvecs[k] = t;
          errors.push_back(rms_error(object, image, r, t));
        } else {
          errors.push_back(reprojection.at<double>(k));
        }
      }
      if (guess != nullptr) {
        cv::Mat r = to_rvec(*guess), t = to_tvec(*guess);
        if (cv::solvePnP(object, image, fit_.K, fit_.distortion, r, t, true,
                         cv::SOLVEPNP_ITERATIVE)) {
          rvecs.push_back(r);
          tvecs.push_back(t);
          errors.push_back(rms_error(object, image, r, t));
        }
      }
      const double best_error = *std::min_element(errors.begin(), errors.end());
      std::size_t best = 0;
      double best_score = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < rvecs.size(); ++k) {
        if (!(errors[k] <= best_error + kAmbiguityPx)) continue;
        const double score = guess != nullptr ? angle_to(rvecs[k], *guess) : tilt(rvecs[k]);
        if (score < best_score) {
          best_score = score;
          best = k;
        }
      }
      rvec = rvecs[best];
      tvec = tvecs[best];
    } else {
      if (guess == nullptr) return false;
      // Three points: P3P is ambiguous; refine from the last pose instead.
      rvec = to_rvec(*guess);
      tvec = to_tvec(*guess);
      if (!cv::solvePnP(object, image, fit_.K, fit_.distortion, rvec, tvec, true,
                        cv::SOLVEPNP_ITERATIVE)) {
        return false;
      }
    }
    Eigen::Vector3d r, t;
    cv::cv2eigen(cv::Mat(rvec.reshape(1, 3)), r);
    cv::cv2eigen(cv::Mat(tvec.reshape(1, 3)), t);
    if (!r.allFinite() || !t.allFinite() || !(t.z() > 0)) return false;
    T = Eigen::Isometry3d::Identity();
    T.linear() = exp_so3(r);
    T.translation() = t;
    return true;
  }

  static cv::Mat to_rvec(const Eigen::Isometry3d& T) {
    const Eigen::Vector3d r = log_so3(T.linear());
    return (cv::Mat_<double>(3, 1) << r.x(), r.y(), r.z());
  }

  static cv::Mat to_tvec(const Eigen::Isometry3d& T) {
    return (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(),
            T.translation().z());
  }

  double rms_error(const std::vector<cv::Point3d>& object, const std::vector<cv::Point2d>& image,
                   const cv::Mat& rvec, const cv::Mat& tvec) const {
    return fit_.rms_error(object, image, rvec, tvec);
  }

  /// Angle between the board's normal and the optical axis [rad].
  static double tilt(const cv::Mat& rvec) {
    Eigen::Vector3d r;
    cv::cv2eigen(cv::Mat(rvec.reshape(1, 3)), r);
    return std::acos(std::clamp(exp_so3(r)(2, 2), -1.0, 1.0));
  }

  static double angle_to(const cv::Mat& rvec, const Eigen::Isometry3d& guess) {
    Eigen::Vector3d r;
    cv::cv2eigen(cv::Mat(rvec.reshape(1, 3)), r);
    return log_so3(exp_so3(r) * guess.linear().transpose()).norm();
  }

  PlanarFit fit_;
  CameraModel camera_;
  double noise_floor_px_ = 0;  // servo.noise_px [px]
  CentreNoise noise_;          // kept across arming: it belongs to the camera and the light
  int armed_frames_ = 1;       // frames the armed pose was averaged over
  bool armed_ = false;
  bool tracked_ = false;  // T_last_ holds a pose (kept by disarm, for re-arming)
  Eigen::Isometry3d T_armed_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_last_ = Eigen::Isometry3d::Identity();
};

/// The thesis's chapter 4.1, with depth: the centre's shift gives x and y, the signed angle
/// between each marker's ray from the centre then and now gives the rotation about z (eq.
/// 4.1 loses the sign), the ratio of the board's longer side gives z, and the shortening of
/// the other side gives the tilt, its sign from which markers look bigger (chapter 5.3).
class GeometricLaw final : public FeatureLaw {
 public:
  using FeatureLaw::FeatureLaw;

  LawResult solve(const Detection& detection) const override {
    if (!armed_) return fail(LawStatus::not_armed);
    const PointFeatures current = features(detection);
    std::array<int, 4> ids{};
    const int n = shared_ids(current, ids);
    if (n < 4) return fail(LawStatus::too_few_markers, n);
    std::array<double, 4> w{};
    board_centre_weights(board_, desired_.valid, w);
    Eigen::Vector2d O = Eigen::Vector2d::Zero(), O_star = Eigen::Vector2d::Zero();
    for (int i = 0; i < 4; ++i) {
      O += w[i] * current.s[i];
      O_star += w[i] * desired_.s[i];
    }
    double rz_sum = 0;
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d a = desired_.s[i] - O_star, b = current.s[i] - O;
      rz_sum += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    }
    const auto side = [](const PointFeatures& f, int i, int j) { return (f.s[i] - f.s[j]).norm(); };
    // A-B and D-C are the horizontal sides, A-D and B-C the vertical ones.
    const double h = side(current, 0, 1) + side(current, 3, 2);
    const double v = side(current, 0, 3) + side(current, 1, 2);
    const double h_star = side(desired_, 0, 1) + side(desired_, 3, 2);
    const double v_star = side(desired_, 0, 3) + side(desired_, 1, 2);
    if (!(h_star > 0 && v_star > 0 && h > 0 && v > 0)) return fail(LawStatus::singular, n);
    const double rh = h / h_star, rv = v / v_star;
    const double scale = std::max(rh, rv);  // the side that turned least
    const double Z_star = c_star_.z();
    const double Z = Z_star / scale;
    const auto size = [&](int i) { return detection.markers[i].size_px; };
    const double top_minus_bottom = size(0) + size(1) - size(2) - size(3);
    const double right_minus_left = size(1) + size(2) - size(0) - size(3);
    LawResult r;
    r.status = LawStatus::ok;
    r.points = n;
    r.displacement << O.x() * Z - O_star.x() * Z_star, O.y() * Z - O_star.y() * Z_star, Z - Z_star,
        std::copysign(std::acos(std::min(1.0, rv / scale)), top_minus_bottom),
        std::copysign(std::acos(std::min(1.0, rh / scale)), right_minus_left), rz_sum / 4;
    return r;
  }
};

}  // namespace

std::unique_ptr<ControlLaw> make_control_law(const ServoSettings& servo, const CameraModel& camera,
                                             const BoardModel& board) {
  switch (servo.law) {
    case LawKind::triangles:
      return std::make_unique<TrianglesLaw>(servo, camera, board);
    case LawKind::least_squares:
      return std::make_unique<LeastSquaresLaw>(servo, camera, board);
    case LawKind::pose:
      return std::make_unique<PoseLaw>(servo, camera, board);
    case LawKind::geometric:
      return std::make_unique<GeometricLaw>(servo, camera, board);
  }
  throw Error("servo.law = " + std::to_string(static_cast<int>(servo.law)) + ": unknown");
}

}  // namespace markerservo
