#include <gtest/gtest.h>

#include <cstdio>

#include "markerservo/config/config.hpp"
#include "markerservo/core/pose.hpp"
#include "markerservo/synth/renderer.hpp"
#include "markerservo/synth/truth.hpp"

namespace markerservo {
namespace {

/// Centroid of the inner colour of marker k, weighting each pixel by how much of the inner
/// colour it holds (its linear colour between the outer and the inner colour). Only pixels
/// that fall well inside the outer square take part, so the plate does not.
Eigen::Vector2d inner_centroid(const cv::Mat& img, const CameraModel& cam, const BoardModel& b,
                               const Eigen::Isometry3d& T, std::size_t k) {
  const Eigen::Vector3f inner = linear_bgr(b.colour(b.markers[k].inner).print);
  const Eigen::Vector3f outer = linear_bgr(b.colour(b.markers[k].outer).print);
  const Eigen::Vector3f d = inner - outer;
  const Eigen::Vector3d n = T.linear().col(2);
  const Eigen::Vector3d t = T.translation();
  const Eigen::Isometry3d T_board_camera = T.inverse();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  double weight = 0;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d p = ray * (n.dot(t) / n.dot(ray));
      const Eigen::Vector3d q = T_board_camera * p;
      const Eigen::Vector2d rel = q.head<2>() - b.markers[k].position;
      if (rel.cwiseAbs().maxCoeff() > 0.4 * b.outer_size) continue;
      const cv::Vec3b px = img.at<cv::Vec3b>(v, u);
      const Eigen::Vector3f c(srgb_to_linear(px[0]), srgb_to_linear(px[1]), srgb_to_linear(px[2]));
      const double alpha =
          std::clamp(static_cast<double>((c - outer).dot(d) / d.squaredNorm()), 0.0, 1.0);
      sum += alpha * Eigen::Vector2d(u, v);
      weight += alpha;
    }
  }
  return sum / weight;
}

SceneState state(const Eigen::Vector3d& t, const Eigen::Vector3d& w) {
  SceneState s;
  s.T_camera_board.linear() = exp_so3(w);
  s.T_camera_board.translation() = t;
  return s;
}

RenderOptions clean_options() {
  RenderOptions o;
  o.hand = false;
  o.background = {false, false};
  return o;
}

/// Area centroid of the projected inner square of marker k (a quadrilateral under a pinhole).
Eigen::Vector2d projected_area_centroid(const CameraModel& cam, const BoardModel& b,
                                        const Eigen::Isometry3d& T, std::size_t k) {
  const double h = 0.5 * b.inner_size;
  std::array<Eigen::Vector2d, 4> q;
  const std::array<Eigen::Vector2d, 4> corners{Eigen::Vector2d(-h, -h), Eigen::Vector2d(h, -h),
                                               Eigen::Vector2d(h, h), Eigen::Vector2d(-h, h)};
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d c = b.markers[k].position + corners[i];
    q[i] = cam.project(T * Eigen::Vector3d(c.x(), c.y(), 0.0));
  }
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = q[i];
    const Eigen::Vector2d& n = q[(i + 1) % 4];
    const double cross = a.x() * n.y() - n.x() * a.y();
    area += cross;
    centroid += cross * (a + n);
  }
  return centroid / (3.0 * area);
}

class CleanRender : public ::testing::TestWithParam<int> {};

// The renderer's own accuracy: the rendered colour's centroid is the centroid of the exact
// projected square. The truth is the projection of the marker centre, which differs from
// that centroid by the perspective bias, small except close up and strongly tilted.
TEST_P(CleanRender, InnerColourCentroidMatchesTheProjectedSquareAndTheTruth) {
  const Config c = default_config();
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), clean_options(), 1);
  const std::array<SceneState, 4> poses{
      state({0, 0, 0.8}, {0, 0, 0}), state({0.031, -0.017, 0.9}, {0.3, -0.25, 0.2}),
      state({-0.1, 0.05, 1.7}, {0.0, 0.4, -0.6}), state({0.01, 0.02, 0.55}, {-0.5, 0.1, 1.2})};
  const SceneState& s = poses[static_cast<std::size_t>(GetParam())];
  const cv::Mat img = r.render({s}, 0);
  const FrameTruth truth = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d centroid = inner_centroid(img, c.camera, c.board, s.T_camera_board, k);
    const Eigen::Vector2d exact = projected_area_centroid(c.camera, c.board, s.T_camera_board, k);
    EXPECT_LT((centroid - exact).norm(), 0.05) << "marker " << kMarkerNames[k];
    const double bias = GetParam() == 3 ? 0.2 : 0.1;  // pose 3: 0.55 m away, tilted 29 deg
    EXPECT_LT((centroid - truth.markers[k].uv).norm(), bias)
        << "marker " << kMarkerNames[k] << " centroid " << centroid.transpose() << " truth "
        << truth.markers[k].uv.transpose();
    EXPECT_DOUBLE_EQ(truth.markers[k].visibility, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Poses, CleanRender, ::testing::Range(0, 4));

TEST(Renderer, SameSeedSameFrameOtherSeedOtherFrame) {
  const Config c = default_config();
  const Lighting l = lighting_preset("evening");
  const SceneState s = state({0.02, 0.0, 0.8}, {0.1, 0.2, 0.0});
  const cv::Mat a = SceneRenderer(c.camera, c.board, l, {}, 5).render({s}, 3);
  const cv::Mat b = SceneRenderer(c.camera, c.board, l, {}, 5).render({s}, 3);
  const cv::Mat other_seed = SceneRenderer(c.camera, c.board, l, {}, 6).render({s}, 3);
  const cv::Mat other_frame = SceneRenderer(c.camera, c.board, l, {}, 5).render({s}, 4);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, other_seed, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(a, other_frame, cv::NORM_L1), 0.0);  // fresh sensor noise every frame
}

TEST(Renderer, PresetsDifferInBrightnessAndNoise) {
  const Config c = default_config();
  const SceneState s = state({0, 0, 0.8}, {0, 0, 0});
  auto frame = [&](const char* preset) {
    return SceneRenderer(c.camera, c.board, lighting_preset(preset), {}, 1).render({s}, 0);
  };
  const double afternoon = cv::mean(frame("afternoon"))[1];
  const double evening = cv::mean(frame("evening"))[1];
  EXPECT_GT(afternoon, evening + 10) << "the evening is dimmer";
  // Noise: two frames differ only by noise; the evening's differ more.
  const cv::Mat e0 =
      SceneRenderer(c.camera, c.board, lighting_preset("evening"), {}, 1).render({s}, 0);
  const cv::Mat e1 =
      SceneRenderer(c.camera, c.board, lighting_preset("evening"), {}, 1).render({s}, 1);
  const cv::Mat a0 =
      SceneRenderer(c.camera, c.board, lighting_preset("afternoon"), {}, 1).render({s}, 0);
  const cv::Mat a1 =
      SceneRenderer(c.camera, c.board, lighting_preset("afternoon"), {}, 1).render({s}, 1);
  EXPECT_GT(cv::norm(e0, e1, cv::NORM_L1), 1.5 * cv::norm(a0, a1, cv::NORM_L1));
}

// The light's colour temperature warms the whole frame (the white balance fixed at 6500 K),
// a stop of exposure doubles the linear light, the lamp brightens its side of the room; the
// preset's own light is the frame without a change.
TEST(Renderer, TheLightChangesWithinARun) {
  const Config c = default_config();
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), {}, 1);
  SceneState state = Scenario("still", 1).at(0.0);
  const cv::Mat preset = r.render({state}, 0);
  state.light = {6500, 0, 0};
  EXPECT_EQ(cv::norm(r.render({state}, 0), preset, cv::NORM_INF), 0.0);
  const auto mean_bgr = [](const cv::Mat& m) { return cv::mean(m); };
  state.light = {3000, 0, 0};
  const cv::Scalar warm = mean_bgr(r.render({state}, 0));
  const cv::Scalar neutral = mean_bgr(preset);
  EXPECT_LT(warm[0] / warm[2], 0.7 * neutral[0] / neutral[2]);  // blue over red falls
  const Eigen::Vector3d g = temperature_gain(3000);
  EXPECT_NEAR(0.0722 * g[0] + 0.7152 * g[1] + 0.2126 * g[2], 1.0, 1e-9);  // same luminance
  EXPECT_NEAR(g[0], 0.265, 0.01);
  EXPECT_NEAR(g[2], 1.705, 0.01);
  EXPECT_EQ(temperature_gain(6500), Eigen::Vector3d::Ones());
  state.light = {6500, -1, 0};
  const cv::Scalar darker = mean_bgr(r.render({state}, 0));
  EXPECT_LT(darker[1], 0.8 * neutral[1]);
  state.light = {6500, 0, 1};
  const cv::Mat lamp = r.render({state}, 0);
  const cv::Rect top_left(0, 0, 160, 120), bottom_right(480, 360, 160, 120);
  const double lift_near = cv::mean(lamp(top_left))[1] - cv::mean(preset(top_left))[1];
  const double lift_far = cv::mean(lamp(bottom_right))[1] - cv::mean(preset(bottom_right))[1];
  EXPECT_GT(lift_near, 10.0);
  EXPECT_GT(lift_near, 2.0 * lift_far);
}

TEST(Renderer, AnyResolutionShowsTheSameScene) {
  Config c = default_config();
  const SceneState s = state({0.05, 0.02, 0.9}, {0.1, 0.1, 0.2});
  const FrameTruth small = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
  c.camera = CameraModel::from_fov(1920, 1080, 60.0);
  const cv::Mat img =
      SceneRenderer(c.camera, c.board, lighting_preset("afternoon"), {}, 1).render({s}, 0);
  EXPECT_EQ(img.cols, 1920);
  EXPECT_EQ(img.rows, 1080);
  const FrameTruth large = compute_truth(c.camera, c.board, s, s.T_camera_board, 0, 0, 0);
  // Three times the width, same field of view: distances from the centre scale by three.
  const Eigen::Vector2d ab_small = small.markers[1].uv - small.markers[0].uv;
  const Eigen::Vector2d ab_large = large.markers[1].uv - large.markers[0].uv;
  EXPECT_NEAR(ab_large.norm() / ab_small.norm(), 3.0, 1e-6);
}

TEST(Renderer, MotionBlurSpreadsAnEdge) {
  const Config c = default_config();
  const SceneRenderer r(c.camera, c.board, lighting_preset("clean"), clean_options(), 1);
  std::vector<SceneState> shutter;
  for (int k = 0; k < 9; ++k) shutter.push_back(state({0.001 * k, 0, 0.8}, {0, 0, 0}));
  const cv::Mat sharp = r.render({shutter[4]}, 0);
  const cv::Mat blurred = r.render(shutter, 0);
  // Count the pixels that are neither plate nor marker colour along marker A's row.
  const FrameTruth t =
      compute_truth(c.camera, c.board, shutter[4], shutter[4].T_camera_board, 0, 0, 0);
  const int row = static_cast<int>(std::lround(t.markers[0].uv.y()));
  auto mixed = [&](const cv::Mat& img) {
    int n = 0;
    for (int u = 1; u < img.cols; ++u) {
      n += cv::norm(img.at<cv::Vec3b>(row, u), img.at<cv::Vec3b>(row, u - 1), cv::NORM_L1) > 6 ? 1
                                                                                               : 0;
    }
    return n;
  };
  EXPECT_GT(mixed(blurred), 2 * mixed(sharp));
}

// A slowly moving board (three instants over the shutter, as in most moving frames): the
// pixels inside one region take a ray per instant instead of sixteen, with the hand and the
// room in view. The image is the full supersampling's but for the shading inside a pixel,
// and the markers' centroids do not move.
TEST(Renderer, UniformPixelsOfAMovingBoardTakeOneRayPerInstantAndLookTheSame) {
  const Config c = default_config();
  RenderOptions adaptive;  // the hand and the room too
  RenderOptions full = adaptive;
  full.adaptive = false;
  const SceneRenderer fast(c.camera, c.board, lighting_preset("clean"), adaptive, 1);
  const SceneRenderer slow(c.camera, c.board, lighting_preset("clean"), full, 1);
  std::vector<SceneState> shutter;
  for (int k = 0; k < 3; ++k) {
    shutter.push_back(state({0.02 + 0.0004 * k, -0.01, 0.9}, {0.3, -0.25, 0.2 + 0.001 * k}));
  }
  const cv::Mat a = fast.render(shutter, 7);
  const cv::Mat b = slow.render(shutter, 7);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  const double mean_diff = cv::mean(diff.reshape(1))[0];
  std::printf("adaptive against full supersampling: %.0f levels at most, %.4f on average\n",
              max_diff, mean_diff);
  EXPECT_LE(max_diff, 2) << "8-bit levels";
  EXPECT_LT(mean_diff, 0.01) << "8-bit levels";
  EXPECT_GT(cv::countNonZero(diff.reshape(1)), 0) << "the same rays: nothing was saved";
  const SceneState& mid = shutter[1];
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d ca = inner_centroid(a, c.camera, c.board, mid.T_camera_board, k);
    const Eigen::Vector2d cb = inner_centroid(b, c.camera, c.board, mid.T_camera_board, k);
    EXPECT_LT((ca - cb).norm(), 0.01) << "marker " << kMarkerNames[k];
  }
}

}  // namespace
}  // namespace markerservo
