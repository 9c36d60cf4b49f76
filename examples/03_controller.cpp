// The controller, frames in and twists out (README.md, "The controller in code"): detects the
// board, arms on the first frame that shows all four markers and prints the twist of every
// tenth frame.
//
//   03_controller [INPUT [FRAMES]]     defaults: synth:axes:clean 60
//
// INPUT is anything `markerservo run --input` takes: a video file, a folder of images,
// synth:SCENARIO[:LIGHTING[:SEED]], a camera (0 or /dev/video0).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/servo_controller.hpp"
#include "markerservo/synth/synth_source.hpp"

int main(int argc, char** argv) try {
  const std::string input = argc > 1 ? argv[1] : "synth:axes:clean";
  const int frames = argc > 2 ? std::atoi(argv[2]) : 60;

  const markerservo::Config config = markerservo::default_config();  // or load_config(path)
  const auto source = markerservo::open_input(input, config);
  markerservo::ServoController controller(config);
  for (int i = 0; i < frames; ++i) {
    const auto frame = source->next();
    if (!frame) break;
    const markerservo::ServoOutput out = controller.update(*frame);
    if (!controller.armed() && controller.arm()) std::printf("frame %d: armed\n", i);
    if (i % 10 != 0) continue;
    const markerservo::Vector6d& t = out.twist;  // camera axes, about the board centre
    std::printf("frame %2d  %-15s  v [%+.4f %+.4f %+.4f] m/s  w [%+.4f %+.4f %+.4f] rad/s\n", i,
                markerservo::status_name(out.status), t[0], t[1], t[2], t[3], t[4], t[5]);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "03_controller: %s\n", e.what());
  return 2;
}
