// Uses the installed library: the default config, one rendered frame and its truth.
#include <markerservo/config/config.hpp>
#include <markerservo/synth/renderer.hpp>
#include <markerservo/synth/truth.hpp>

#include <cstdio>

int main() {
  const markerservo::Config c = markerservo::default_config();
  const markerservo::Scenario scenario("axes", 1);
  const markerservo::SceneRenderer renderer(c.camera, c.board,
                                            markerservo::lighting_preset("clean"), {}, 1);
  const cv::Mat frame = renderer.render({scenario.at(0.0)}, 0);
  const auto truth = markerservo::compute_truth(c.camera, c.board, scenario.at(0.0),
                                                scenario.at(0.0).T_camera_board, 0, 0.0, 0.0);
  std::printf("frame %dx%d, marker A at (%.2f, %.2f)\n", frame.cols, frame.rows,
              truth.markers[0].uv.x(), truth.markers[0].uv.y());
  return frame.cols == c.camera.width && truth.markers[0].visibility == 1.0 ? 0 : 1;
}
