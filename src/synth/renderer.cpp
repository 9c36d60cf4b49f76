#include "markerservo/synth/renderer.hpp"

#include <algorithm>
#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "markerservo/synth/hand.hpp"

namespace markerservo {
namespace {

// Region ids of a ray's hit, front to back; markers use 4 + 3 * marker + level with level
// 0 inner, 1 outer, 2 filter.
constexpr int kBackground = 0;
constexpr int kPlate = 1;
constexpr int kHandFront = 2;
constexpr int kHandBack = 3;
constexpr int kMarkerBase = 4;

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
  auto x = static_cast<std::uint32_t>(u) * 0x8da6b343u ^ static_cast<std::uint32_t>(v) * 0xd8163841u ^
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

}  // namespace

/// One instant of the shutter, in the float form the inner loop wants.
struct SceneRenderer::Exposure {
  Eigen::Matrix3f R;  // board to camera
  Eigen::Vector3f t;  // board centre in the camera frame [m]
  Eigen::Vector3f n;  // board z axis in the camera frame
  float n_dot_t = 0;
  float light = 1;           // ambient + diffuse * cos(incidence)
  Eigen::Vector2f spec_xy;   // where the light's mirror image sits on the board [m]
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
      const double r2 = (std::pow(u - 0.5 * (w - 1), 2) + std::pow(v - 0.5 * (h - 1), 2)) /
                        (diag * diag);
      const double g = 1.0 + 0.5 * lighting_.gradient * (du * dir.x() + dv * dir.y());
      row[u] = static_cast<float>(std::max(0.05, g * (1.0 - lighting_.vignette * r2)));
    }
  }

  // The room, lit by the ambient light and the lamp as a wall facing the camera is.
  const cv::Mat room = render_background({w, h}, board_, seed_, options_.background);
  background_linear_.create(h, w, CV_32FC3);
  const auto wall_light = static_cast<float>(lighting_.ambient + 0.6 * lighting_.diffuse);
  for (int v = 0; v < h; ++v) {
    const auto* src = room.ptr<cv::Vec3b>(v);
    auto* dst = background_linear_.ptr<cv::Vec3f>(v);
    const auto* light = illumination_.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      for (int c = 0; c < 3; ++c) dst[u][c] = srgb_to_linear(src[u][c]) * wall_light * light[u];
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
      for (int i = 0; i <= w; ++i) pixels.emplace_back(static_cast<float>(i - 0.5), static_cast<float>(j - 0.5));
    }
    const cv::Matx33d K(camera_.fx, 0, camera_.cx, 0, camera_.fy, camera_.cy, 0, 0, 1);
    std::vector<cv::Point2f> rays;
    cv::undistortPoints(pixels, rays, K, std::vector<double>(camera_.distortion.begin(), camera_.distortion.end()));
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
    albedo_[kMarkerBase + 3 * k] = linear_bgr(board_.colour(m.inner).print);
    albedo_[kMarkerBase + 3 * k + 1] = linear_bgr(board_.colour(m.outer).print);
    if (m.filter) albedo_[kMarkerBase + 3 * k + 2] = linear_bgr(board_.colour(*m.filter).print);
  }
}

cv::Mat SceneRenderer::render(const std::vector<SceneState>& shutter,
                              std::uint64_t frame_index) const {
  cv::Mat linear = background_linear_.clone();
  render_board(shutter, linear);
  cv::Mat out;
  finish(linear, frame_index, out);
  return out;
}

void SceneRenderer::render_board(const std::vector<SceneState>& shutter, cv::Mat& linear) const {
  const int w = camera_.width;
  const int h = camera_.height;
  const auto L = lighting_.light_position.cast<float>();
  const auto sigma2 = static_cast<float>(2.0 * lighting_.specular_sigma * lighting_.specular_sigma);

  std::vector<Exposure> ex(shutter.size());
  double umin = w, vmin = h, umax = -1, vmax = -1;
  bool unbounded = false;
  for (std::size_t k = 0; k < shutter.size(); ++k) {
    const Eigen::Isometry3d& T = shutter[k].T_camera_board;
    Exposure& e = ex[k];
    e.R = T.linear().cast<float>();
    e.t = T.translation().cast<float>();
    e.n = e.R.col(2);
    e.n_dot_t = e.n.dot(e.t);
    const Eigen::Vector3f front = e.n_dot_t > 0 ? Eigen::Vector3f(-e.n) : e.n;
    const float cos_in = std::max(0.0f, front.dot((L - e.t).normalized()));
    e.light = static_cast<float>(lighting_.ambient + lighting_.diffuse * cos_in);
    // The highlight sits where the ray from the camera's mirror image to the light meets the
    // board; it exists only when light and camera are on the same side.
    const float nl = e.n.dot(L);
    const float s = -e.n_dot_t / (nl - 2.0f * e.n_dot_t);
    if (lighting_.specular > 0 && s > 0 && s < 1) {
      const Eigen::Vector3f mirror = 2.0f * e.n_dot_t * e.n;
      const Eigen::Vector3f p = mirror + s * (L - mirror) - e.t;
      e.spec_xy = {e.R.col(0).dot(p), e.R.col(1).dot(p)};
      e.spec_peak = static_cast<float>(lighting_.specular) * cos_in;
    }
    e.hand = HandShape(shutter[k].hand, board_);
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

    // The image box that can show anything of the board or the hand.
    std::vector<Eigen::Vector2f> outline;
    const auto hw = static_cast<float>(0.5 * board_.width);
    const auto hh = static_cast<float>(0.5 * board_.height);
    for (const auto& c : {Eigen::Vector2f(-hw, -hh), Eigen::Vector2f(hw, -hh),
                          Eigen::Vector2f(hw, hh), Eigen::Vector2f(-hw, hh)}) {
      outline.push_back(c);
    }
    if (options_.hand) {
      for (const Capsule& c : e.hand.fingers) {
        for (const auto& end : {c.a, c.b}) {
          outline.push_back(end + Eigen::Vector2f(-c.radius, -c.radius));
          outline.push_back(end + Eigen::Vector2f(c.radius, c.radius));
        }
      }
      const Capsule& f = e.hand.forearm;
      for (const auto& end : {f.a, f.b}) {
        for (const auto& o : {Eigen::Vector2f(-1, -1), Eigen::Vector2f(1, -1),
                              Eigen::Vector2f(1, 1), Eigen::Vector2f(-1, 1)}) {
          outline.push_back(end + f.radius * o);
        }
      }
    }
    for (const Eigen::Vector2f& q : outline) {
      const Eigen::Vector3d p = T * Eigen::Vector3d(q.x(), q.y(), 0.0);
      if (p.z() < 0.02) {
        unbounded = true;
        continue;
      }
      const Eigen::Vector2d uv = camera_.project(p);
      umin = std::min(umin, uv.x());
      umax = std::max(umax, uv.x());
      vmin = std::min(vmin, uv.y());
      vmax = std::max(vmax, uv.y());
    }
  }
  int u0 = 0, v0 = 0, u1 = w - 1, v1 = h - 1;
  if (!unbounded) {
    // Two pixels of margin for distortion between the outline points.
    u0 = std::max(0, static_cast<int>(std::floor(umin)) - 2);
    v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 2);
    u1 = std::min(w - 1, static_cast<int>(std::ceil(umax)) + 2);
    v1 = std::min(h - 1, static_cast<int>(std::ceil(vmax)) + 2);
  }
  if (u0 > u1 || v0 > v1) return;

  const auto hw = static_cast<float>(0.5 * board_.width);
  const auto hh = static_cast<float>(0.5 * board_.height);
  const auto half_inner = static_cast<float>(0.5 * board_.inner_size);
  const auto half_outer = static_cast<float>(0.5 * board_.outer_size);
  const auto half_filter = static_cast<float>(0.5 * board_.filter_size);
  std::array<Eigen::Vector2f, 4> centres;
  for (std::size_t k = 0; k < 4; ++k) centres[k] = board_.markers[k].position.cast<float>();
  const bool draw_hand = options_.hand;

  // Region of a board-plane point, and the hand's rim shading where the hand is hit.
  auto classify = [&](const Exposure& e, const Eigen::Vector2f& q, float& shade) -> int {
    if (draw_hand && e.fingers_box.contains(q)) {
      shade = e.hand.front(q);
      if (shade > 0) return kHandFront;
    }
    if (std::abs(q.x()) <= hw && std::abs(q.y()) <= hh) {
      for (int k = 0; k < 4; ++k) {
        const float m = std::max(std::abs(q.x() - centres[static_cast<std::size_t>(k)].x()),
                                 std::abs(q.y() - centres[static_cast<std::size_t>(k)].y()));
        if (m <= half_inner) return kMarkerBase + 3 * k;
        if (m <= half_outer) return kMarkerBase + 3 * k + 1;
        if (m <= half_filter) return kMarkerBase + 3 * k + 2;
      }
      return kPlate;
    }
    if (draw_hand && e.forearm_box.contains(q)) {
      shade = e.hand.back(q);
      if (shade > 0) return kHandBack;
    }
    return kBackground;
  };

  auto ray_at = [&](int i, int j, float a, float b) -> Eigen::Vector2f {
    // Bilinear between the four corner rays of pixel (i, j): exact for a pinhole camera.
    const std::size_t stride = static_cast<std::size_t>(w + 1);
    const std::size_t k = static_cast<std::size_t>(j) * stride + static_cast<std::size_t>(i);
    const Eigen::Vector2f& r00 = corner_rays_[k];
    const Eigen::Vector2f& r10 = corner_rays_[k + 1];
    const Eigen::Vector2f& r01 = corner_rays_[k + stride];
    const Eigen::Vector2f& r11 = corner_rays_[k + stride + 1];
    return (1 - b) * ((1 - a) * r00 + a * r10) + b * ((1 - a) * r01 + a * r11);
  };

  auto radiance = [&](const Exposure& e, int id, const Eigen::Vector2f& q, float shade,
                      float illum, const cv::Vec3f& bg) -> Eigen::Vector3f {
    if (id == kBackground) return {bg[0], bg[1], bg[2]};
    Eigen::Vector3f c = albedo_[static_cast<std::size_t>(id)] * (e.light * illum);
    if (id == kHandFront || id == kHandBack) return c * shade;
    if (e.spec_peak > 0) {
      const float g = e.spec_peak * std::exp(-(q - e.spec_xy).squaredNorm() / sigma2) * illum;
      c.array() += g;
    }
    return c;
  };

  const int S = std::clamp(options_.supersample, 1, 8);
  const int N = S * S;
  const int T = static_cast<int>(ex.size());
  const bool still = T == 1;

  // For a still frame, a pixel whose four corners see the same region is uniform enough for
  // one ray; only edge pixels get the full supersampling.
  const int bw = u1 - u0 + 1;
  const int bh = v1 - v0 + 1;
  std::vector<std::int8_t> corner_id;
  if (still) {
    corner_id.resize(static_cast<std::size_t>((bw + 1) * (bh + 1)));
    for (int j = 0; j <= bh; ++j) {
      for (int i = 0; i <= bw; ++i) {
        const Eigen::Vector2f& r =
            corner_rays_[static_cast<std::size_t>((v0 + j) * (w + 1) + (u0 + i))];
        Eigen::Vector2f q;
        float shade = 0;
        const int id = ex[0].hit(r.x(), r.y(), q) ? classify(ex[0], q, shade) : kBackground;
        corner_id[static_cast<std::size_t>(j * (bw + 1) + i)] = static_cast<std::int8_t>(id);
      }
    }
  }

  for (int v = v0; v <= v1; ++v) {
    auto* row = linear.ptr<cv::Vec3f>(v);
    const auto* light_row = illumination_.ptr<float>(v);
    for (int u = u0; u <= u1; ++u) {
      const cv::Vec3f bg = row[u];
      const float illum = light_row[u];
      bool uniform = false;
      if (still) {
        const std::size_t k = static_cast<std::size_t>((v - v0) * (bw + 1) + (u - u0));
        const std::int8_t id = corner_id[k];
        uniform = id == corner_id[k + 1] && id == corner_id[k + static_cast<std::size_t>(bw) + 1] &&
                  id == corner_id[k + static_cast<std::size_t>(bw) + 2];
        if (uniform && id == kBackground) continue;
      }
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      const int samples = uniform ? 1 : N;
      for (int s = 0; s < samples; ++s) {
        // Stratified and jittered: a regular grid would quantise the coverage of every pixel
        // along a straight edge alike, and bias the centroid of a square by up to 1/(2S) px.
        const float a = uniform ? 0.5f : (static_cast<float>(s % S) + jitter(u, v, 2 * s)) / static_cast<float>(S);
        const float b = uniform ? 0.5f : (static_cast<float>(s / S) + jitter(u, v, 2 * s + 1)) / static_cast<float>(S);
        // A fixed permutation of the samples over the shutter instants: 11 is prime to N.
        const Exposure& e = ex[static_cast<std::size_t>(((s * 11) % N) * T / N)];
        const Eigen::Vector2f r = ray_at(u, v, a, b);
        Eigen::Vector2f q;
        float shade = 0;
        const int id = e.hit(r.x(), r.y(), q) ? classify(e, q, shade) : kBackground;
        sum += radiance(e, id, q, shade, illum, bg);
      }
      sum /= static_cast<float>(samples);
      row[u] = {sum.x(), sum.y(), sum.z()};
    }
  }
}

void SceneRenderer::finish(const cv::Mat& linear_in, std::uint64_t frame_index, cv::Mat& out) const {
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
  for (int c = 0; c < 3; ++c) gain[static_cast<std::size_t>(c)] = static_cast<float>(lighting_.exposure * lighting_.cast[c]);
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
