#include "markerservo/synth/renderer.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "markerservo/core/tag_codes.hpp"
#include "markerservo/synth/hand.hpp"

namespace markerservo {
namespace {

// Region ids of a ray's hit, front to back; markers use 4 + 3 * marker + level with level
// 0 inner, 1 outer, 2 filter.
constexpr int kBackground = 0;
constexpr int kPlate = 1;
constexpr int kHandFront = 2;
constexpr int kHandBack = 3;
// Not a region: the instants of the shutter see different ones (BoardShader::corner_regions).
constexpr int kMixed = -1;
constexpr int kMarkerBase = 4;

// The printed black of a tag board's codes (a laser printer's black, not a perfect one).
constexpr Rgb kTagInk{25, 25, 25};

/// Linear [0, 1] to sRGB 8 bit through a table fine enough for 8-bit output.
class SrgbEncoder {
 public:
  static constexpr int kSize = 8192;
  SrgbEncoder() {
    for (int i = 0; i < kSize; ++i) {
      const double v = static_cast<double>(i) / (kSize - 1);
      const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
      table_[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::lround(255.0 * s));
    }
  }
  [[nodiscard]] std::uint8_t operator()(float v) const {
    const float c = std::clamp(v, 0.0f, 1.0f);
    return table_[static_cast<std::size_t>(c * (kSize - 1) + 0.5f)];
  }

 private:
  std::array<std::uint8_t, kSize> table_{};
};

/// A deterministic hash of (u, v, s) to [0, 1): the jitter of sample s in pixel (u, v).
float jitter(int u, int v, int s) {
  auto x = static_cast<std::uint32_t>(u) * 0x8da6b343u ^
           static_cast<std::uint32_t>(v) * 0xd8163841u ^
           static_cast<std::uint32_t>(s) * 0xcb1ab31fu;
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return static_cast<float>(x >> 8) * (1.0f / 16777216.0f);
}

const SrgbEncoder& encoder() {
  static const SrgbEncoder e;
  return e;
}

// The nearest to the camera's plane [m] a point of the board's or the hand's outline may
// come and still bound the image box: nearer, its projection runs off towards infinity.
constexpr double kMinOutlineDepth = 0.02;

// Pixels of margin around the projected outline, for distortion between its points.
constexpr int kBoxMargin = 2;

// Most samples per pixel along each axis (8 -> 64 rays).
constexpr int kMaxSupersample = 8;

// The step through the shutter instants from one sample to the next: a prime, so prime to
// every N = S * S (S <= 8), which makes s -> s * 11 mod N a permutation of the samples.
constexpr int kShutterStride = 11;

// Where a uniform pixel's one ray passes, as a fraction of the pixel: its centre.
constexpr float kPixelCentre = 0.5f;

/// One instant of the shutter, in the float form the inner loop wants.
struct Exposure {
  Eigen::Matrix3f R;  // board to camera
  Eigen::Vector3f t;  // board centre in the camera frame [m]
  Eigen::Vector3f n;  // board z axis in the camera frame
  float n_dot_t = 0;
  float light = 1;          // ambient + diffuse * cos(incidence)
  float lamp_light = 0;     // the desk lamp's cos(incidence)
  Eigen::Vector2f spec_xy;  // where the light's mirror image sits on the board [m]
  float spec_peak = 0;
  HandShape hand;
  Eigen::AlignedBox2f fingers_box;  // board-plane bounds of the fingers and of the forearm,
  Eigen::AlignedBox2f forearm_box;  // outside which HandShape::front and back are 0

  /// Where the ray through normalised image point (x, y) meets the board plane, in board
  /// coordinates; false when the plane is behind the camera along that ray.
  bool hit(float x, float y, Eigen::Vector2f& q) const {
    const float nd = n.x() * x + n.y() * y + n.z();
    if (std::abs(nd) < 1e-9f) return false;
    const float lambda = n_dot_t / nd;
    if (lambda <= 0) return false;
    const Eigen::Vector3f d(lambda * x - t.x(), lambda * y - t.y(), lambda - t.z());
    q = {R.col(0).dot(d), R.col(1).dot(d)};
    return true;
  }
};

/// Where the board's squares are, in the float form the inner loop wants [m].
struct BoardLayout {
  explicit BoardLayout(const BoardModel& board, bool hand)
      : hw(static_cast<float>(0.5 * board.width)),
        hh(static_cast<float>(0.5 * board.height)),
        half_inner(static_cast<float>(0.5 * board.inner_size)),
        half_outer(static_cast<float>(0.5 * board.outer_size)),
        half_filter(static_cast<float>(0.5 * board.filter_size)),
        tags(is_tag_board(board.kind)),
        draw_hand(hand) {
    for (std::size_t k = 0; k < 4; ++k) {
      centres[k] = board.markers[k].position.cast<float>();
      if (tags) {
        const cv::Mat c = tag_cells(board, board.markers[k].id);
        cells_across = c.rows;
        ink[k].assign(c.datastart, c.dataend);
      }
    }
    cell = cells_across > 0 ? 2 * half_outer / static_cast<float>(cells_across) : 0;
  }
  float hw, hh;                                  // half the board's width and height
  float half_inner, half_outer, half_filter;     // half the squares' sides
  std::array<Eigen::Vector2f, 4> centres;        // the markers' centres
  bool tags;                                     // a tag board: each outer square is a code
  int cells_across = 0;                          // a code's cells along a side, border included
  float cell = 0;                                // a cell's side [m]
  std::array<std::vector<std::uint8_t>, 4> ink;  // each code's cells, row by row, 0 for ink
  bool draw_hand;

  /// A tag board's marker k at board point q, inside its square: its region id, the
  /// inner one (ink) or the outer one (paper). Row 0 of the code lies towards the board's
  /// -y, column 0 towards -x: the code as printed, upright.
  [[nodiscard]] int tag_region(int k, const Eigen::Vector2f& q) const {
    const Eigen::Vector2f d = q - centres[static_cast<std::size_t>(k)];
    const int last = cells_across - 1;
    const int col = std::clamp(static_cast<int>(std::floor((d.x() + half_outer) / cell)), 0, last);
    const int row = std::clamp(static_cast<int>(std::floor((d.y() + half_outer) / cell)), 0, last);
    const bool paper =
        ink[static_cast<std::size_t>(k)][static_cast<std::size_t>(row * cells_across + col)] != 0;
    return kMarkerBase + 3 * k + (paper ? 1 : 0);
  }
};

/// The instant of the shutter at `state`, lit by `lighting`.
Exposure exposure_at(const SceneState& state, const Lighting& lighting, const Lamp& lamp,
                     const BoardModel& board) {
  const Eigen::Vector3f L = lighting.light_position.cast<float>();
  const Eigen::Isometry3d& T = state.T_camera_board;
  Exposure e;
  e.R = T.linear().cast<float>();
  e.t = T.translation().cast<float>();
  e.n = e.R.col(2);
  e.n_dot_t = e.n.dot(e.t);
  const Eigen::Vector3f front = e.n_dot_t > 0 ? Eigen::Vector3f(-e.n) : e.n;
  const float cos_in = std::max(0.0f, front.dot((L - e.t).normalized()));
  e.light = static_cast<float>(lighting.ambient + lighting.diffuse * cos_in);
  const Eigen::Vector3f lamp_at = lamp.position.cast<float>();
  e.lamp_light = std::max(0.0f, front.dot((lamp_at - e.t).normalized()));
  // The highlight sits where the ray from the camera's mirror image to the light meets the
  // board; it exists only when light and camera are on the same side.
  const float nl = e.n.dot(L);
  const float s = -e.n_dot_t / (nl - 2.0f * e.n_dot_t);
  if (lighting.specular > 0 && s > 0 && s < 1) {
    const Eigen::Vector3f mirror = 2.0f * e.n_dot_t * e.n;
    const Eigen::Vector3f p = mirror + s * (L - mirror) - e.t;
    e.spec_xy = {e.R.col(0).dot(p), e.R.col(1).dot(p)};
    e.spec_peak = static_cast<float>(lighting.specular) * cos_in;
  }
  e.hand = HandShape(state.hand, board);
  for (const Capsule& c : e.hand.fingers) {
    for (const Eigen::Vector2f& end : {c.a, c.b}) {
      e.fingers_box.extend(end - Eigen::Vector2f::Constant(c.radius));
      e.fingers_box.extend(end + Eigen::Vector2f::Constant(c.radius));
    }
  }
  for (const Eigen::Vector2f& end : {e.hand.forearm.a, e.hand.forearm.b}) {
    e.forearm_box.extend(end - Eigen::Vector2f::Constant(e.hand.forearm.radius));
    e.forearm_box.extend(end + Eigen::Vector2f::Constant(e.hand.forearm.radius));
  }
  return e;
}

/// Board-plane points [m] whose image bounds everything of the board and, with
/// `with_hand`, of the hand.
std::vector<Eigen::Vector2f> outline(const BoardModel& board, const HandShape& hand,
                                     bool with_hand) {
  std::vector<Eigen::Vector2f> points;
  const auto hw = static_cast<float>(0.5 * board.width);
  const auto hh = static_cast<float>(0.5 * board.height);
  for (const auto& c : {Eigen::Vector2f(-hw, -hh), Eigen::Vector2f(hw, -hh),
                        Eigen::Vector2f(hw, hh), Eigen::Vector2f(-hw, hh)}) {
    points.push_back(c);
  }
  if (!with_hand) return points;
  for (const Capsule& c : hand.fingers) {
    for (const auto& end : {c.a, c.b}) {
      points.push_back(end + Eigen::Vector2f(-c.radius, -c.radius));
      points.push_back(end + Eigen::Vector2f(c.radius, c.radius));
    }
  }
  const Capsule& f = hand.forearm;
  for (const auto& end : {f.a, f.b}) {
    for (const auto& o : {Eigen::Vector2f(-1, -1), Eigen::Vector2f(1, -1), Eigen::Vector2f(1, 1),
                          Eigen::Vector2f(-1, 1)}) {
      points.push_back(end + f.radius * o);
    }
  }
  return points;
}

/// The pixel bounds of projected points, or unbounded when one lies too near the camera.
struct ImageBounds {
  double umin, vmin, umax = -1, vmax = -1;
  bool unbounded = false;

  void extend(const CameraModel& camera, const Eigen::Isometry3d& T_camera_board,
              const std::vector<Eigen::Vector2f>& points) {
    for (const Eigen::Vector2f& q : points) {
      const Eigen::Vector3d p = T_camera_board * Eigen::Vector3d(q.x(), q.y(), 0.0);
      if (p.z() < kMinOutlineDepth) {
        unbounded = true;
        continue;
      }
      const Eigen::Vector2d uv = camera.project(p);
      umin = std::min(umin, uv.x());
      umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y());
      vmax = std::max(vmax, uv.y());
    }
  }

  /// The pixels inside the bounds, with a margin, clipped to a w x h image; the whole
  /// image when unbounded; nullopt when none.
  [[nodiscard]] std::optional<cv::Rect> pixels(int w, int h) const {
    int u0 = 0, v0 = 0, u1 = w - 1, v1 = h - 1;
    if (!unbounded) {
      u0 = std::max(0, static_cast<int>(std::floor(umin)) - kBoxMargin);
      v0 = std::max(0, static_cast<int>(std::floor(vmin)) - kBoxMargin);
      u1 = std::min(w - 1, static_cast<int>(std::ceil(umax)) + kBoxMargin);
      v1 = std::min(h - 1, static_cast<int>(std::ceil(vmax)) + kBoxMargin);
    }
    if (u0 > u1 || v0 > v1) return std::nullopt;
    return cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1);
  }
};

/// Region of a board-plane point, and the hand's rim shading where the hand is hit.
int region(const Exposure& e, const BoardLayout& b, const Eigen::Vector2f& q, float& shade) {
  if (b.draw_hand && e.fingers_box.contains(q)) {
    shade = e.hand.front(q);
    if (shade > 0) return kHandFront;
  }
  if (std::abs(q.x()) <= b.hw && std::abs(q.y()) <= b.hh) {
    for (int k = 0; k < 4; ++k) {
      const float m = std::max(std::abs(q.x() - b.centres[static_cast<std::size_t>(k)].x()),
                               std::abs(q.y() - b.centres[static_cast<std::size_t>(k)].y()));
      if (b.tags) {
        if (m <= b.half_outer) return b.tag_region(k, q);
        continue;
      }
      if (m <= b.half_inner) return kMarkerBase + 3 * k;
      if (m <= b.half_outer) return kMarkerBase + 3 * k + 1;
      if (m <= b.half_filter) return kMarkerBase + 3 * k + 2;
    }
    return kPlate;
  }
  if (b.draw_hand && e.forearm_box.contains(q)) {
    shade = e.hand.back(q);
    if (shade > 0) return kHandBack;
  }
  return kBackground;
}

/// What a ray sees, drawn from the board for the instants of the shutter.
class BoardShader {
 public:
  BoardShader(const std::vector<Exposure>& ex, const BoardLayout& layout,
              const std::vector<Eigen::Vector2f>& corner_rays, int w,
              const std::vector<Eigen::Vector3f>& albedo, float sigma2, int supersample,
              const Eigen::Vector3f& main_colour, const Eigen::Vector3f& lamp_colour)
      : ex_(ex),
        layout_(layout),
        corner_rays_(corner_rays),
        w_(w),
        albedo_(albedo),
        sigma2_(sigma2),
        S_(std::clamp(supersample, 1, kMaxSupersample)),
        N_(S_ * S_),
        T_(static_cast<int>(ex.size())),
        main_(main_colour),
        lamp_(lamp_colour),
        changed_(main_colour != Eigen::Vector3f::Ones() || lamp_colour != Eigen::Vector3f::Zero()) {
  }

  /// The region ids that every instant of the shutter shows at the corners of the pixels in
  /// `box`, (box.width + 1) x (box.height + 1), row by row; kMixed where the instants differ.
  [[nodiscard]] std::vector<std::int8_t> corner_regions(const cv::Rect& box) const {
    const int bw = box.width, bh = box.height;
    std::vector<std::int8_t> ids(static_cast<std::size_t>((bw + 1) * (bh + 1)));
    for (int t = 0; t < T_; ++t) {
      const Exposure& e = ex_[static_cast<std::size_t>(t)];
      for (int j = 0; j <= bh; ++j) {
        for (int i = 0; i <= bw; ++i) {
          const std::size_t k = static_cast<std::size_t>(j * (bw + 1) + i);
          if (t > 0 && ids[k] == kMixed) continue;
          const Eigen::Vector2f& r =
              corner_rays_[static_cast<std::size_t>((box.y + j) * (w_ + 1) + (box.x + i))];
          Eigen::Vector2f q;
          float shade = 0;
          const auto id = static_cast<std::int8_t>(
              e.hit(r.x(), r.y(), q) ? region(e, layout_, q, shade) : kBackground);
          ids[k] = t == 0 || ids[k] == id ? id : static_cast<std::int8_t>(kMixed);
        }
      }
    }
    return ids;
  }

  /// Whether finding the uniform pixels (corner_regions, a ray per corner and instant) costs
  /// less than it saves: with few instants, when the board is still or moves slowly.
  [[nodiscard]] bool worth_finding_uniform_pixels() const { return 4 * T_ <= N_; }

  /// The mean radiance of pixel (u, v) over its samples, under the light field `illum` and
  /// the lamp's `lamp_illum` in front of the room's `bg`. A `uniform` pixel (one region at its
  /// corners over the whole shutter) takes one ray through its centre per instant.
  [[nodiscard]] Eigen::Vector3f pixel(int u, int v, bool uniform, float illum, float lamp_illum,
                                      const cv::Vec3f& bg) const {
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    const int samples = uniform ? T_ : N_;
    for (int s = 0; s < samples; ++s) {
      // Stratified and jittered: a regular grid would quantise the coverage of every pixel
      // along a straight edge alike, and bias the centroid of a square by up to 1/(2S) px.
      const float a =
          uniform ? kPixelCentre
                  : (static_cast<float>(s % S_) + jitter(u, v, 2 * s)) / static_cast<float>(S_);
      const float b =
          uniform ? kPixelCentre
                  : (static_cast<float>(s / S_) + jitter(u, v, 2 * s + 1)) / static_cast<float>(S_);
      // A fixed permutation of the samples over the shutter instants.
      const Exposure& e =
          ex_[static_cast<std::size_t>(uniform ? s : ((s * kShutterStride) % N_) * T_ / N_)];
      const Eigen::Vector2f r = ray_at(u, v, a, b);
      Eigen::Vector2f q;
      float shade = 0;
      const int id = e.hit(r.x(), r.y(), q) ? region(e, layout_, q, shade) : kBackground;
      sum += radiance(e, id, q, shade, illum, lamp_illum, bg);
    }
    sum /= static_cast<float>(samples);
    return sum;
  }

 private:
  /// Bilinear between the four corner rays of pixel (i, j): exact for a pinhole camera.
  [[nodiscard]] Eigen::Vector2f ray_at(int i, int j, float a, float b) const {
    const std::size_t stride = static_cast<std::size_t>(w_ + 1);
    const std::size_t k = static_cast<std::size_t>(j) * stride + static_cast<std::size_t>(i);
    const Eigen::Vector2f& r00 = corner_rays_[k];
    const Eigen::Vector2f& r10 = corner_rays_[k + 1];
    const Eigen::Vector2f& r01 = corner_rays_[k + stride];
    const Eigen::Vector2f& r11 = corner_rays_[k + stride + 1];
    return (1 - b) * ((1 - a) * r00 + a * r10) + b * ((1 - a) * r01 + a * r11);
  }

  [[nodiscard]] Eigen::Vector3f radiance(const Exposure& e, int id, const Eigen::Vector2f& q,
                                         float shade, float illum, float lamp_illum,
                                         const cv::Vec3f& bg) const {
    if (id == kBackground) return {bg[0], bg[1], bg[2]};
    const Eigen::Vector3f& albedo = albedo_[static_cast<std::size_t>(id)];
    Eigen::Vector3f c = changed_
                            ? Eigen::Vector3f(albedo.cwiseProduct(
                                  main_ * (e.light * illum) + lamp_ * (e.lamp_light * lamp_illum)))
                            : Eigen::Vector3f(albedo * (e.light * illum));
    if (id == kHandFront || id == kHandBack) return c * shade;
    if (e.spec_peak > 0) {
      const float g = e.spec_peak * std::exp(-(q - e.spec_xy).squaredNorm() / sigma2_) * illum;
      if (changed_) {
        c += g * main_;
      } else {
        c.array() += g;
      }
    }
    return c;
  }

  const std::vector<Exposure>& ex_;
  const BoardLayout& layout_;
  const std::vector<Eigen::Vector2f>& corner_rays_;
  int w_;
  const std::vector<Eigen::Vector3f>& albedo_;
  float sigma2_;
  int S_, N_, T_;         // samples per axis, per pixel, shutter instants
  Eigen::Vector3f main_;  // the main light's colour, relative to the preset's (linear BGR)
  Eigen::Vector3f lamp_;  // the desk lamp's colour and output (linear BGR)
  bool changed_;          // either differs from the preset's light
};

/// The main light's colour under `change`, relative to the preset's (linear BGR).
Eigen::Vector3f main_colour(const LightChange& change) {
  if (change.temperature_k == LightChange{}.temperature_k) return Eigen::Vector3f::Ones();
  return temperature_gain(change.temperature_k).cast<float>();
}

/// The desk lamp's colour times its output under `change` (linear BGR).
Eigen::Vector3f lamp_colour(const Lamp& lamp, const LightChange& change) {
  if (change.lamp <= 0) return Eigen::Vector3f::Zero();
  return (temperature_gain(lamp.temperature_k) * (lamp.irradiance * change.lamp)).cast<float>();
}

}  // namespace

SceneRenderer::SceneRenderer(const CameraModel& camera, const BoardModel& board,
                             const Lighting& lighting, const RenderOptions& options,
                             std::uint64_t seed)
    : camera_(camera), board_(board), lighting_(lighting), options_(options), seed_(seed) {
  const int w = camera_.width;
  const int h = camera_.height;

  // The light field: a linear gradient and a vignette, normalised to a mean near one.
  illumination_.create(h, w, CV_32F);
  const Eigen::Vector2d dir = lighting_.gradient_direction.normalized();
  const double diag = std::hypot(0.5 * w, 0.5 * h);
  for (int v = 0; v < h; ++v) {
    auto* row = illumination_.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const double du = (u - 0.5 * (w - 1)) / (0.5 * w);
      const double dv = (v - 0.5 * (h - 1)) / (0.5 * w);
      const double r2 =
          (std::pow(u - 0.5 * (w - 1), 2) + std::pow(v - 0.5 * (h - 1), 2)) / (diag * diag);
      const double g = 1.0 + 0.5 * lighting_.gradient * (du * dir.x() + dv * dir.y());
      row[u] = static_cast<float>(std::max(0.05, g * (1.0 - lighting_.vignette * r2)));
    }
  }

  // The room, lit by the ambient light and the lamp as a wall facing the camera is.
  const cv::Mat room = render_background({w, h}, board_, seed_, options_.background);
  background_linear_.create(h, w, CV_32FC3);
  room_albedo_.create(h, w, CV_32FC3);
  const auto wall_light = static_cast<float>(lighting_.ambient + 0.6 * lighting_.diffuse);
  for (int v = 0; v < h; ++v) {
    const auto* src = room.ptr<cv::Vec3b>(v);
    auto* dst = background_linear_.ptr<cv::Vec3f>(v);
    auto* albedo = room_albedo_.ptr<cv::Vec3f>(v);
    const auto* light = illumination_.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) {
        albedo[u][c] = srgb_to_linear(src[u][c]);
        dst[u][c] = albedo[u][c] * wall_light * light[u];
      }
    }
  }

  // The desk lamp's pool of light: brightest at its centre, falling off with the distance.
  lamp_field_.create(h, w, CV_32F);
  for (int v = 0; v < h; ++v) {
    auto* row = lamp_field_.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const double du = (u - lamp_.pool_centre.x() * w) / (lamp_.pool_radius * w);
      const double dv = (v - lamp_.pool_centre.y() * h) / (lamp_.pool_radius * w);
      row[u] = static_cast<float>(1.0 / (1.0 + du * du + dv * dv));
    }
  }

  // Normalised rays through every pixel corner: corner (i, j) is at pixel (i - 0.5, j - 0.5).
  corner_rays_.resize(static_cast<std::size_t>((w + 1) * (h + 1)));
  if (camera_.is_pinhole()) {
    for (int j = 0; j <= h; ++j) {
      for (int i = 0; i <= w; ++i) {
        corner_rays_[static_cast<std::size_t>(j * (w + 1) + i)] = {
            static_cast<float>((i - 0.5 - camera_.cx) / camera_.fx),
            static_cast<float>((j - 0.5 - camera_.cy) / camera_.fy)};
      }
    }
  } else {
    std::vector<cv::Point2f> pixels;
    pixels.reserve(corner_rays_.size());
    for (int j = 0; j <= h; ++j) {
      for (int i = 0; i <= w; ++i)
        pixels.emplace_back(static_cast<float>(i - 0.5), static_cast<float>(j - 0.5));
    }
    const cv::Matx33d K(camera_.fx, 0, camera_.cx, 0, camera_.fy, camera_.cy, 0, 0, 1);
    std::vector<cv::Point2f> rays;
    cv::undistortPoints(pixels, rays, K,
                        std::vector<double>(camera_.distortion.begin(), camera_.distortion.end()));
    for (std::size_t k = 0; k < rays.size(); ++k) corner_rays_[k] = {rays[k].x, rays[k].y};
  }

  // Albedo per region id.
  albedo_.assign(static_cast<std::size_t>(kMarkerBase + 12), Eigen::Vector3f::Zero());
  albedo_[kPlate] = linear_bgr(board_.plate);
  const Eigen::Vector3f skin = linear_bgr({222, 170, 138});
  albedo_[kHandFront] = skin;
  albedo_[kHandBack] = 0.85f * skin;
  for (std::size_t k = 0; k < 4; ++k) {
    const MarkerSpec& m = board_.markers[k];
    if (is_tag_board(board_.kind)) {
      // A tag's code: black ink, and the plate's white between.
      albedo_[kMarkerBase + 3 * k] = linear_bgr(kTagInk);
      albedo_[kMarkerBase + 3 * k + 1] = albedo_[kPlate];
      continue;
    }
    albedo_[kMarkerBase + 3 * k] = linear_bgr(board_.colour(m.inner).print);
    albedo_[kMarkerBase + 3 * k + 1] = linear_bgr(board_.colour(m.outer).print);
    if (m.filter) albedo_[kMarkerBase + 3 * k + 2] = linear_bgr(board_.colour(*m.filter).print);
  }
}

cv::Mat SceneRenderer::render(const std::vector<SceneState>& shutter,
                              std::uint64_t frame_index) const {
  const LightChange& change = shutter[shutter.size() / 2].light;
  cv::Mat linear;
  if (change.temperature_k == LightChange{}.temperature_k && change.lamp <= 0) {
    linear = background_linear_.clone();
  } else {
    // The room under the main light's colour and the lamp's, as a wall facing both.
    const Eigen::Vector3f main_light = main_colour(change);
    const Eigen::Vector3f lamp = lamp_colour(lamp_, change);
    linear.create(background_linear_.size(), CV_32FC3);
    for (int v = 0; v < linear.rows; ++v) {
      const auto* bg = background_linear_.ptr<cv::Vec3f>(v);
      const auto* albedo = room_albedo_.ptr<cv::Vec3f>(v);
      const auto* pool = lamp_field_.ptr<float>(v);
      auto* dst = linear.ptr<cv::Vec3f>(v);
      for (int u = 0; u < linear.cols; ++u) {
        for (int c = 0; c < 3; ++c)
          dst[u][c] = bg[u][c] * main_light[c] + albedo[u][c] * lamp[c] * pool[u];
      }
    }
  }
  render_board(shutter, change, linear);
  cv::Mat out;
  finish(linear, frame_index, change, out);
  return out;
}

void SceneRenderer::render_board(const std::vector<SceneState>& shutter, const LightChange& change,
                                 cv::Mat& linear) const {
  const int w = camera_.width;
  const int h = camera_.height;
  const auto sigma2 = static_cast<float>(2.0 * lighting_.specular_sigma * lighting_.specular_sigma);

  std::vector<Exposure> ex;
  ex.reserve(shutter.size());
  // The image box that can show anything of the board or the hand.
  ImageBounds bounds{static_cast<double>(w), static_cast<double>(h)};
  for (const SceneState& state : shutter) {
    ex.push_back(exposure_at(state, lighting_, lamp_, board_));
    bounds.extend(camera_, state.T_camera_board, outline(board_, ex.back().hand, options_.hand));
  }
  const std::optional<cv::Rect> box = bounds.pixels(w, h);
  if (!box) return;

  const BoardLayout layout(board_, options_.hand);
  const BoardShader shader(ex, layout, corner_rays_, w, albedo_, sigma2, options_.supersample,
                           main_colour(change), lamp_colour(lamp_, change));
  // A pixel whose four corners see the same region at every instant of the shutter is uniform
  // enough for one ray per instant; only edge pixels get the full supersampling.
  const bool find_uniform = options_.adaptive && shader.worth_finding_uniform_pixels();
  const int bw = box->width;
  std::vector<std::int8_t> corner_id;
  if (find_uniform) corner_id = shader.corner_regions(*box);

  for (int v = box->y; v < box->y + box->height; ++v) {
    auto* row = linear.ptr<cv::Vec3f>(v);
    const auto* light_row = illumination_.ptr<float>(v);
    const auto* lamp_row = lamp_field_.ptr<float>(v);
    for (int u = box->x; u < box->x + box->width; ++u) {
      bool uniform = false;
      if (find_uniform) {
        const std::size_t k = static_cast<std::size_t>((v - box->y) * (bw + 1) + (u - box->x));
        const std::int8_t id = corner_id[k];
        uniform = id != kMixed && id == corner_id[k + 1] &&
                  id == corner_id[k + static_cast<std::size_t>(bw) + 1] &&
                  id == corner_id[k + static_cast<std::size_t>(bw) + 2];
        if (uniform && id == kBackground) continue;
      }
      const Eigen::Vector3f sum = shader.pixel(u, v, uniform, light_row[u], lamp_row[u], row[u]);
      row[u] = {sum.x(), sum.y(), sum.z()};
    }
  }
}

void SceneRenderer::finish(const cv::Mat& linear_in, std::uint64_t frame_index,
                           const LightChange& change, cv::Mat& out) const {
  cv::Mat linear;
  if (lighting_.lens_blur > 0) {
    cv::GaussianBlur(linear_in, linear, {0, 0}, lighting_.lens_blur);
  } else {
    linear = linear_in;
  }
  const bool noisy = lighting_.read_noise > 0 || lighting_.shot_noise > 0;
  cv::Mat noise;
  if (noisy) {
    noise.create(linear.size(), CV_32FC3);
    cv::RNG rng(seed_ * 0x2545F4914F6CDD1Dull + frame_index * 0x9E3779B97F4A7C15ull + 1);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  }
  std::array<float, 3> gain{};
  const double exposure = lighting_.exposure * std::exp2(change.exposure_stops);
  for (int c = 0; c < 3; ++c)
    gain[static_cast<std::size_t>(c)] = static_cast<float>(exposure * lighting_.cast[c]);
  const auto read2 = static_cast<float>(lighting_.read_noise * lighting_.read_noise);
  const auto shot = static_cast<float>(lighting_.shot_noise);
  const SrgbEncoder& enc = encoder();
  out.create(linear.size(), CV_8UC3);
  for (int v = 0; v < linear.rows; ++v) {
    const auto* src = linear.ptr<cv::Vec3f>(v);
    const auto* n = noisy ? noise.ptr<cv::Vec3f>(v) : nullptr;
    auto* dst = out.ptr<cv::Vec3b>(v);
    for (int u = 0; u < linear.cols; ++u) {
      for (int c = 0; c < 3; ++c) {
        float x = src[u][c] * gain[static_cast<std::size_t>(c)];
        if (n != nullptr) x += std::sqrt(read2 + shot * std::max(x, 0.0f)) * n[u][c];
        dst[u][c] = enc(x);
      }
    }
  }
  if (lighting_.jpeg_quality > 0) {
    std::vector<std::uint8_t> buffer;
    cv::imencode(".jpg", out, buffer, {cv::IMWRITE_JPEG_QUALITY, lighting_.jpeg_quality});
    out = cv::imdecode(buffer, cv::IMREAD_COLOR);
  }
}

}  // namespace markerservo
