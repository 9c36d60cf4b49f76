// libFuzzer target: arbitrary bytes as a frame for every detector (the colour board's fast
// and reference ones, the ArUco and AprilTag boards' ones), frame after frame, so that
// tracking state is fuzzed too. Build and run with scripts/fuzz.sh.
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/detector.hpp"

namespace {

/// The default board's geometry with four tags of `kind` (aruco or apriltag), ids 0..3.
markerservo::Config tag_config(const char* kind) {
  return markerservo::parse_config(std::string("board:\n  kind: ") + kind +
                                       "\n  markers:\n"
                                       "    A: {position: [-0.075, -0.044], id: 0}\n"
                                       "    B: {position: [0.075, -0.044], id: 1}\n"
                                       "    C: {position: [0.075, 0.044], id: 2}\n"
                                       "    D: {position: [-0.075, 0.044], id: 3}\n",
                                   "fuzz tag board");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const markerservo::Config config = markerservo::default_config();
  static auto fast = markerservo::make_detector(config.board, config.camera, {"fast", true});
  static auto reference =
      markerservo::make_detector(config.board, config.camera, {"reference", false});
  static const markerservo::Config aruco_config = tag_config("aruco");
  static auto aruco = markerservo::make_detector(aruco_config.board, config.camera, {"fast", true});
  static const markerservo::Config apriltag_config = tag_config("apriltag");
  static auto apriltag =
      markerservo::make_detector(apriltag_config.board, config.camera, {"fast", true});
  if (size < 3) return 0;
  // The first bytes choose the frame's shape and type; the rest are its pixels, repeated.
  const int width = 1 + data[0] % 96;
  const int height = 1 + data[1] % 96;
  static constexpr int kTypes[] = {CV_8UC3, CV_8UC3, CV_8UC3, CV_8UC1, CV_8UC4, CV_16UC3};
  const int type = kTypes[data[2] % 6];
  cv::Mat frame(height, width, type);
  const std::size_t bytes = frame.total() * frame.elemSize();
  for (std::size_t i = 0; i < bytes; ++i) frame.data[i] = size > 3 ? data[3 + i % (size - 3)] : 0;
  const markerservo::Detection a = fast->detect(frame);
  const markerservo::Detection b = reference->detect(frame);
  const markerservo::Detection c = aruco->detect(frame);
  const markerservo::Detection d4 = apriltag->detect(frame);
  for (const auto& d : {a, b, c, d4}) {
    for (const auto& m : d.markers) {
      if (m.status == markerservo::MarkerStatus::found && !m.uv.allFinite()) __builtin_trap();
    }
  }
  return 0;
}
