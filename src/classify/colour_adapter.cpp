#include "markerservo/classify/colour_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "markerservo/classify/hsv.hpp"
#include "markerservo/core/colour.hpp"

namespace markerservo {
namespace {

// Smallest outer square [px] measured: its inner square's middle must hold a 3 x 3 grid of
// samples clear of the blurred edge.
constexpr double kMinOuterPx = 12.0;

// A sample at or above this 8-bit level may be clipped: its channel says nothing of the light.
constexpr int kClipLevel = 250;

// Least linear level of a channel whose ratio to its reference is taken: below, noise rules.
constexpr float kMinLevel = 0.04f;

// Linear level below which a reference is surely not clipped (8-bit 250 is 0.956).
constexpr float kUnclippedLevel = 0.93f;

// Least patches that must measure a channel for its gain to move.
constexpr int kMinPatches = 2;

// Change of a gain [relative] below which the classifier's maps are not rebuilt.
constexpr float kMinChange = 0.002f;

// Margin of a plate patch from every marker and from the plate's edge [m].
constexpr double kPlateMargin = 0.003;

/// The gains applied for a correction of `log_gains`. A clipped channel says only that the
/// light was at least that bright: a gain below 1 on it would colour what is white (a bright
/// plate turns cyan under a warm cast). The correction therefore only brightens: all gains
/// are raised until the least is 1, when one is below; none beyond `bound` (a log).
Eigen::Vector3f applied_gains(const Eigen::Vector3f& log_gains, float bound) {
  return (log_gains.array() - std::min(0.0f, log_gains.minCoeff())).min(bound).exp();
}

int colour_index(const BoardModel& board, const std::string& name) {
  for (std::size_t i = 0; i < board.colours.size(); ++i) {
    if (board.colours[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

/// A 3 x 3 grid of points `spacing` apart around `centre` [m].
std::vector<Eigen::Vector2d> grid(const Eigen::Vector2d& centre, double spacing) {
  std::vector<Eigen::Vector2d> g;
  for (int j = -1; j <= 1; ++j) {
    for (int i = -1; i <= 1; ++i) g.push_back(centre + spacing * Eigen::Vector2d(i, j));
  }
  return g;
}

/// The weighted median of (value, weight) pairs; precondition: not empty.
float weighted_median(std::vector<std::pair<float, float>>& v) {
  std::sort(v.begin(), v.end());
  float total = 0;
  for (const auto& p : v) total += p.second;
  float run = 0;
  for (const auto& p : v) {
    run += p.second;
    if (run >= 0.5f * total) return p.first;
  }
  return v.back().first;
}

}  // namespace

ColourAdapter::ColourAdapter(const BoardModel& board, const ClassifierSettings& settings)
    : board_(board), settings_(settings) {
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSpec& m = board_.markers[k];
    const int marker = static_cast<int>(k);
    patches_.push_back(
        {grid(m.position, 0.2 * board_.inner_size), colour_index(board_, m.inner), marker});
    // The middle of the outer square's band, in eight directions.
    const double r = 0.25 * (board_.inner_size + board_.outer_size);
    Patch outer{{}, colour_index(board_, m.outer), marker};
    for (int j = -1; j <= 1; ++j) {
      for (int i = -1; i <= 1; ++i) {
        if (i != 0 || j != 0) outer.xy.push_back(m.position + r * Eigen::Vector2d(i, j));
      }
    }
    patches_.push_back(std::move(outer));
  }
  // The plate: its centre and the middles between neighbouring markers, where they are clear
  // of every marker and of the plate's edge.
  std::vector<Eigen::Vector2d> centres{Eigen::Vector2d::Zero()};
  for (std::size_t k = 0; k < 4; ++k) {
    centres.push_back(0.5 * (board_.markers[k].position + board_.markers[(k + 1) % 4].position));
  }
  const double spacing = kPlateMargin;
  for (const Eigen::Vector2d& c : centres) {
    Patch plate{grid(c, spacing), -1, -1};
    const bool clear = std::all_of(plate.xy.begin(), plate.xy.end(), [&](const Eigen::Vector2d& p) {
      if (std::abs(p.x()) > 0.5 * board_.width - kPlateMargin ||
          std::abs(p.y()) > 0.5 * board_.height - kPlateMargin) {
        return false;
      }
      return std::all_of(board_.markers.begin(), board_.markers.end(), [&](const MarkerSpec& m) {
        return (p - m.position).cwiseAbs().maxCoeff() > 0.5 * board_.marker_extent() + kPlateMargin;
      });
    });
    if (clear) patches_.push_back(std::move(plate));
  }
  reference_.assign(patches_.size(), Eigen::Vector3f::Zero());
  reference_count_.assign(patches_.size(), 0);
  in_range_at_reference_.assign(patches_.size(), false);
}

void ColourAdapter::reset(ColourLut& lut) {
  std::fill(reference_.begin(), reference_.end(), Eigen::Vector3f::Zero());
  std::fill(reference_count_.begin(), reference_count_.end(), 0);
  reference_frames_ = 0;
  log_gains_.setZero();
  if (lut.gains() != std::array<float, 3>{1, 1, 1}) lut.set_gains({1, 1, 1});
}

bool ColourAdapter::in_range(const Eigen::Vector3f& linear, int colour) const {
  std::array<std::uint8_t, 3> bgr{};
  for (int c = 0; c < 3; ++c) {
    const float x = std::clamp(linear[c], 0.0f, 1.0f);
    const double e = x <= 0.0031308f ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
    bgr[static_cast<std::size_t>(c)] = static_cast<std::uint8_t>(std::lround(255.0 * e));
  }
  const Hsv8 hsv = bgr_to_hsv(bgr[0], bgr[1], bgr[2]);
  return board_.colours[static_cast<std::size_t>(colour)].hsv.contains(hsv.h, hsv.s, hsv.v);
}

bool ColourAdapter::accept(const std::vector<Measured>& m, const Eigen::Vector3f& gains) const {
  for (std::size_t i = 0; i < patches_.size(); ++i) {
    if (!m[i].valid) continue;
    const Eigen::Vector3f corrected = m[i].linear.cwiseProduct(gains);
    const int colour = patches_[i].colour;
    if (colour >= 0) {
      // A square in its range when tracking began must be in it now.
      if (in_range_at_reference_[i] && !in_range(corrected, colour)) return false;
      continue;
    }
    // The plate must never pass for a marker's colour.
    for (const MarkerSpec& spec : board_.markers) {
      for (const std::string* name : {&spec.inner, &spec.outer}) {
        const int k = colour_index(board_, *name);
        if (k >= 0 && in_range(corrected, k)) return false;
      }
    }
  }
  return true;
}

bool ColourAdapter::update(const cv::Mat& bgr, const std::array<Eigen::Vector2d, 4>& uv,
                           const std::array<double, 4>& outer_px, const std::array<bool, 4>& found,
                           ColourLut& lut) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return false;
  int n_found = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    if (!found[k]) continue;
    if (!(outer_px[k] >= kMinOuterPx)) return false;
    ++n_found;
  }
  if (n_found < 3) return false;
  std::vector<cv::Point2f> from, to;
  for (std::size_t k = 0; k < 4; ++k) {
    from.emplace_back(static_cast<float>(board_.markers[k].position.x()),
                      static_cast<float>(board_.markers[k].position.y()));
    to.emplace_back(static_cast<float>(uv[k].x()), static_cast<float>(uv[k].y()));
  }
  const cv::Matx33d H(cv::getPerspectiveTransform(from, to));
  const std::array<float, 256>& linear = srgb_to_linear_table();

  std::vector<Measured> m(patches_.size());
  for (std::size_t i = 0; i < patches_.size(); ++i) {
    Measured& out = m[i];
    const int marker = patches_[i].marker;
    out.valid = marker < 0 || found[static_cast<std::size_t>(marker)];
    if (!out.valid) continue;
    for (const Eigen::Vector2d& q : patches_[i].xy) {
      const cv::Vec3d p = H * cv::Vec3d(q.x(), q.y(), 1.0);
      if (!(p[2] > 0)) {
        out.valid = false;
        break;
      }
      const auto u = static_cast<int>(std::lround(p[0] / p[2]));
      const auto v = static_cast<int>(std::lround(p[1] / p[2]));
      if (u < 0 || v < 0 || u >= bgr.cols || v >= bgr.rows) {
        out.valid = false;
        break;
      }
      const cv::Vec3b& px = bgr.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        out.linear[c] += linear[px[c]];
        out.clipped[static_cast<std::size_t>(c)] =
            out.clipped[static_cast<std::size_t>(c)] || px[c] >= kClipLevel;
      }
    }
    if (out.valid) out.linear /= static_cast<float>(patches_[i].xy.size());
  }

  if (!has_reference()) {
    for (std::size_t i = 0; i < patches_.size(); ++i) {
      if (!m[i].valid) continue;
      reference_[i] += m[i].linear;
      ++reference_count_[i];
    }
    if (++reference_frames_ == kReferenceFrames) {
      for (std::size_t i = 0; i < patches_.size(); ++i) {
        if (reference_count_[i] > 0) reference_[i] /= static_cast<float>(reference_count_[i]);
        in_range_at_reference_[i] = reference_count_[i] > 0 && patches_[i].colour >= 0 &&
                                    in_range(reference_[i], patches_[i].colour);
      }
    }
    return true;
  }

  // Per channel, the weighted median over the patches of reference / measured, weighted by
  // the reference: bright patches (the plate, a square's own channel) say the most. A sample
  // clipped now says nothing; one clipped in the reference only gives a lower bound of the
  // ratio, taken as it is (the correction then falls short, never overshoots).
  Eigen::Vector3f target = log_gains_;
  for (int c = 0; c < 3; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    std::vector<std::pair<float, float>> ratios;
    for (std::size_t i = 0; i < patches_.size(); ++i) {
      if (!m[i].valid || reference_count_[i] == 0 || m[i].clipped[cc]) continue;
      const float r = reference_[i][c];
      const float x = m[i].linear[c];
      if (r < kMinLevel || x < kMinLevel) continue;
      ratios.emplace_back(std::log(r / x), r);
    }
    if (static_cast<int>(ratios.size()) >= kMinPatches) {
      target[c] = weighted_median(ratios);
    }
  }
  // A channel no patch measures (all of them clipped, or too dark) keeps its gain, but a
  // sample clipped now that was not in the reference bounds it: the light there grew by at
  // least 1 / (reference / measured), so the gain is at most that ratio.
  for (int c = 0; c < 3; ++c) {
    const auto cc = static_cast<std::size_t>(c);
    for (std::size_t i = 0; i < patches_.size(); ++i) {
      const float r = reference_[i][c];
      if (!m[i].valid || reference_count_[i] == 0 || !m[i].clipped[cc] || r < kMinLevel ||
          r > kUnclippedLevel) {
        continue;
      }
      target[c] = std::min(target[c], std::log(r / m[i].linear[c]));
    }
  }
  const auto bound = static_cast<float>(std::log(settings_.max_gain));
  const auto rate = static_cast<float>(settings_.adaptation_rate);
  const Eigen::Vector3f next =
      (log_gains_ + rate * (target - log_gains_)).cwiseMax(-bound).cwiseMin(bound);
  const Eigen::Vector3f gains = applied_gains(next, bound);
  if (!accept(m, gains)) return true;
  apply(lut, next);
  return true;
}

void ColourAdapter::apply(ColourLut& lut, const Eigen::Vector3f& log_gains) {
  log_gains_ = log_gains;
  const Eigen::Vector3f gains =
      applied_gains(log_gains_, static_cast<float>(std::log(settings_.max_gain)));
  const std::array<float, 3>& now = lut.gains();
  bool changed = false;
  for (std::size_t c = 0; c < 3; ++c) {
    changed = changed || std::abs(gains[static_cast<int>(c)] / now[c] - 1.0f) > kMinChange;
  }
  // No correction left is set exactly, so that the classifier is the calibrated one again.
  if (log_gains_.isZero() && now != std::array<float, 3>{1, 1, 1}) changed = true;
  if (changed) lut.set_gains({gains[0], gains[1], gains[2]});
}

}  // namespace markerservo
