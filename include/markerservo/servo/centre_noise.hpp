#pragma once

#include <deque>
#include <optional>

namespace markerservo {

/// A robust running estimate of the marker centres' noise, one standard deviation per image
/// axis [px], from the pose fit's reprojection residuals. With four markers and the pose's
/// six degrees of freedom, a frame's residual sum of squares over 2N - 6 = 2 estimates
/// sigma^2 (a chi-square of 2 degrees of freedom, scaled); the median of those over the last
/// `window` frames, divided by the median of chi^2_2 / 2 (ln 2), estimates sigma^2, and a
/// few frames of any residual move it by a few ranks only. The residuals see the noise the
/// pose fit cannot absorb, which is the noise that moves the pose.
class CentreNoise {
 public:
  /// Keeps the last `window` frames [frames] and gives an estimate from `min_frames` on;
  /// throws Error unless 1 <= min_frames <= window.
  explicit CentreNoise(int window = 150, int min_frames = 10);

  /// Adds one frame's residual sum of squares over four measured centres [px^2]; a
  /// non-finite or negative value is ignored.
  void add(double residual_ss_px2);

  /// The estimate [px]; none while fewer than min_frames frames were added.
  [[nodiscard]] std::optional<double> sigma() const;

  /// Frames the estimate is taken over [frames].
  [[nodiscard]] int frames() const { return static_cast<int>(s2_.size()); }

  /// Forgets every frame.
  void reset() { s2_.clear(); }

 private:
  int window_;
  int min_frames_;
  std::deque<double> s2_;  // per-frame estimates of sigma^2 [px^2], oldest first
};

}  // namespace markerservo
