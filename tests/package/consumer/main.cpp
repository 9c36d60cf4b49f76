// Uses the installed core alone (markerservo::core): the default config, a board drawn with
// OpenCV here (no renderer of the library's), and a ServoController armed on one frame that
// commands +vx when the board moves right on the next.
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <markerservo/config/config.hpp>
#include <markerservo/servo_controller.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace {

cv::Scalar bgr(const markerservo::Rgb& c) { return {double(c.b), double(c.g), double(c.r)}; }

/// A square of side `side` [m] about `centre` on the board plane, projected and filled.
void fill_square(cv::Mat& image, const markerservo::CameraModel& camera,
                 const Eigen::Isometry3d& T_camera_board, const Eigen::Vector2d& centre,
                 double side_x, double side_y, const cv::Scalar& colour) {
  std::vector<cv::Point> corners;
  for (const auto& [sx, sy] :
       std::array<std::array<double, 2>, 4>{{{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}}}) {
    const Eigen::Vector3d p(centre.x() + sx * side_x, centre.y() + sy * side_y, 0.0);
    const Eigen::Vector2d uv = camera.project(T_camera_board * p);
    corners.emplace_back(int(std::lround(uv.x())), int(std::lround(uv.y())));
  }
  cv::fillConvexPoly(image, corners, colour, cv::LINE_AA);
}

/// The board facing the camera at (x, 0, 0.8) m on a grey wall.
cv::Mat draw_board(const markerservo::Config& c, double x) {
  cv::Mat image(c.camera.height, c.camera.width, CV_8UC3, cv::Scalar(110, 110, 110));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, 0.0, 0.8);
  fill_square(image, c.camera, T, {0, 0}, c.board.width, c.board.height, bgr(c.board.plate));
  for (const markerservo::MarkerSpec& m : c.board.markers) {
    const double outer = c.board.outer_size, inner = c.board.inner_size;
    fill_square(image, c.camera, T, m.position, outer, outer, bgr(c.board.colour(m.outer).print));
    fill_square(image, c.camera, T, m.position, inner, inner, bgr(c.board.colour(m.inner).print));
  }
  return image;
}

}  // namespace

int main() {
  markerservo::Config c = markerservo::default_config();
  c.servo.arm_frames = 1;  // arm on the first frame
  markerservo::ServoController controller(c);
  const markerservo::ServoOutput first = controller.update(draw_board(c, 0.0));
  const bool armed = controller.arm();
  const markerservo::ServoOutput moved = controller.update(draw_board(c, 0.03));
  std::printf("markers found %d, armed %s, status %s, vx %+.4f m/s\n", first.detection.found(),
              armed ? "yes" : "no", markerservo::status_name(moved.status), moved.twist[0]);
  return first.detection.found() == 4 && armed && moved.valid() && moved.twist[0] > 0.01 ? 0 : 1;
}
