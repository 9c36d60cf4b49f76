#include "markerservo/synth/background.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <random>

namespace markerservo {
namespace {

cv::Scalar bgr(const Rgb& c) { return {double(c.b), double(c.g), double(c.r)}; }

class Painter {
 public:
  Painter(cv::Mat& image, std::uint64_t seed) : img_(image), rng_(seed), s_(image.cols / 640.0) {}

  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  double s() const { return s_; }
  int px(double v) const { return static_cast<int>(std::lround(v * s_)); }
  cv::Point at(double x, double y) const { return {px(x), px(y)}; }

  cv::Scalar muted() {
    const double base = uniform(70, 200);
    return {base + uniform(-25, 25), base + uniform(-25, 25), base + uniform(-25, 25)};
  }
  cv::Scalar saturated() {
    // Any hue, high saturation: books, posters and toys are colourful.
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(uniform(0, 180), uniform(120, 255), uniform(90, 240)));
    cv::Mat out;
    cv::cvtColor(hsv, out, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = out.at<cv::Vec3b>(0, 0);
    return {double(c[0]), double(c[1]), double(c[2])};
  }

  void rect(cv::Point a, cv::Point b, const cv::Scalar& c) {
    cv::rectangle(img_, a, b, c, cv::FILLED, cv::LINE_AA);
  }
  void rotated_square(cv::Point2f centre, float side, float angle_deg, const cv::Scalar& c) {
    const cv::RotatedRect r(centre, {side, side}, angle_deg);
    cv::Point2f p[4];
    r.points(p);
    std::vector<cv::Point> q;
    // Sub-pixel corners via the shift argument keep small squares honest.
    for (const cv::Point2f& v : p) q.emplace_back(cvRound(v.x * 16), cvRound(v.y * 16));
    cv::fillConvexPoly(img_, q, c, cv::LINE_AA, 4);
  }

  cv::Mat& img_;
  std::mt19937_64 rng_;
  double s_;
};

void paint_room(Painter& p, cv::Mat& img) {
  img.setTo(p.muted());
  // Low-frequency texture on the wall: plaster, shadows.
  cv::Mat noise(8, 8, CV_32F);
  for (int i = 0; i < 64; ++i) noise.at<float>(i) = static_cast<float>(p.uniform(0.9, 1.1));
  cv::resize(noise, noise, img.size(), 0, 0, cv::INTER_CUBIC);
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  cv::Mat n3;
  cv::merge(std::vector<cv::Mat>{noise, noise, noise}, n3);
  cv::multiply(f, n3, f);
  f.convertTo(img, CV_8UC3);

  // A door frame and a window on the wall.
  p.rect(p.at(p.uniform(20, 120), p.uniform(10, 60)), p.at(p.uniform(160, 230), 480), p.muted());
  p.rect(p.at(p.uniform(430, 480), p.uniform(20, 50)),
         p.at(p.uniform(560, 630), p.uniform(150, 200)), p.muted());
  // A shelf of books at the upper left: narrow rectangles of any colour, marker colours too.
  double x = p.uniform(10, 60);
  const double shelf = p.uniform(120, 170);
  p.rect(p.at(x - 8, shelf), p.at(x + 220, shelf + 8), p.muted());
  while (x < 240) {
    const double bw = p.uniform(7, 16);
    const double bh = p.uniform(35, 60);
    p.rect(p.at(x, shelf - bh), p.at(x + bw, shelf), p.saturated());
    x += bw + p.uniform(0, 3);
  }
  // Posters with colourful shapes.
  for (int i = 0; i < 2; ++i) {
    const double px0 = p.uniform(380, 560);
    const double py0 = p.uniform(220, 330);
    p.rect(p.at(px0, py0), p.at(px0 + 70, py0 + 95), p.muted());
    for (int k = 0; k < 5; ++k) {
      cv::circle(img, p.at(px0 + p.uniform(10, 60), py0 + p.uniform(10, 85)),
                 p.px(p.uniform(4, 14)), p.saturated(), cv::FILLED, cv::LINE_AA);
    }
  }
  // The operator behind the board: shirt, neck, face and hair. Skin is close to red in hue.
  const cv::Scalar skin(p.uniform(120, 150), p.uniform(150, 175), p.uniform(200, 230));
  const double cx = p.uniform(290, 350);
  std::vector<cv::Point> shirt{p.at(cx - 150, 480), p.at(cx - 110, 330), p.at(cx + 110, 330),
                               p.at(cx + 150, 480)};
  cv::fillConvexPoly(img, shirt, p.pick(2) == 0 ? p.saturated() : p.muted(), cv::LINE_AA);
  p.rect(p.at(cx - 22, 290), p.at(cx + 22, 340), skin);
  cv::ellipse(img, p.at(cx, 230), cv::Size(p.px(58), p.px(75)), 0, 0, 360, skin, cv::FILLED,
              cv::LINE_AA);
  cv::ellipse(img, p.at(cx, 185), cv::Size(p.px(62), p.px(40)), 0, 180, 360,
              cv::Scalar(p.uniform(20, 60), p.uniform(30, 70), p.uniform(40, 90)), cv::FILLED,
              cv::LINE_AA);
  // Cables.
  for (int i = 0; i < 3; ++i) {
    std::vector<cv::Point> line;
    double y = p.uniform(350, 470);
    for (double xx = 0; xx <= 640; xx += 40) {
      y += p.uniform(-12, 12);
      line.push_back(p.at(xx, y));
    }
    cv::polylines(img, line, false, cv::Scalar(30, 30, 30), std::max(1, p.px(3)), cv::LINE_AA);
  }
}

void paint_distractors(Painter& p, cv::Mat& img, const BoardModel& board) {
  // A tag board's markers have no colours to imitate.
  if (is_tag_board(board.kind)) return;
  // Blobs in every marker colour, about a marker's size at one metre.
  const double marker_px = 0.04 / 1.0 * 554.0;  // outer square at 1 m, 640 px wide view
  std::vector<std::string> names;
  for (const MarkerSpec& m : board.markers) {
    for (const std::string& c : {m.inner, m.outer}) {
      if (std::find(names.begin(), names.end(), c) == names.end()) names.push_back(c);
    }
  }
  for (const std::string& name : names) {
    const cv::Scalar c = bgr(board.colour(name).print);
    for (int k = 0; k < 2; ++k) {
      const cv::Point2f centre(static_cast<float>(p.px(p.uniform(20, 620))),
                               static_cast<float>(p.px(p.uniform(20, 460))));
      if (p.pick(2) == 0) {
        cv::circle(img, centre, p.px(p.uniform(0.2, 0.6) * marker_px), c, cv::FILLED, cv::LINE_AA);
      } else {
        p.rotated_square(centre, static_cast<float>(p.s() * p.uniform(0.3, 0.9) * marker_px),
                         static_cast<float>(p.uniform(0, 90)), c);
      }
    }
  }
  // Two look-alike markers away from the image centre: exact copies of markers A and C.
  const double ratio = board.inner_size / board.outer_size;
  const std::array<cv::Point2f, 2> where{
      cv::Point2f(static_cast<float>(p.px(p.uniform(520, 600))),
                  static_cast<float>(p.px(p.uniform(40, 110)))),
      cv::Point2f(static_cast<float>(p.px(p.uniform(40, 120))),
                  static_cast<float>(p.px(p.uniform(370, 440))))};
  for (std::size_t i = 0; i < 2; ++i) {
    const MarkerSpec& m = board.markers[i == 0 ? 0 : 2];
    const auto side = static_cast<float>(p.s() * marker_px * p.uniform(0.8, 1.2));
    const auto angle = static_cast<float>(p.uniform(-30, 30));
    if (m.filter)
      p.rotated_square(where[i], side * static_cast<float>(board.filter_size / board.outer_size),
                       angle, bgr(board.colour(*m.filter).print));
    p.rotated_square(where[i], side, angle, bgr(board.colour(m.outer).print));
    p.rotated_square(where[i], side * static_cast<float>(ratio), angle,
                     bgr(board.colour(m.inner).print));
  }
}

}  // namespace

cv::Mat render_background(const cv::Size& size, const BoardModel& board, std::uint64_t seed,
                          const BackgroundOptions& options) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(140, 140, 140));
  Painter p(img, seed * 0xD1B54A32D192ED03ull + 7);
  if (options.clutter) paint_room(p, img);
  if (options.distractors) paint_distractors(p, img, board);
  return img;
}

}  // namespace markerservo
