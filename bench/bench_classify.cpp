// Per-pixel colour classification on one 640x480 synthetic frame, on one core: the BGR-to-HSV
// conversion alone, the thesis's masks (HSV + cv::inRange per colour, then its smoothing,
// dilations and threshold) and the fused lookup-table classifier. Prints figures; not a test.
// Google Benchmark's options apply, e.g. --benchmark_repetitions=5.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "markerservo/classify/colour_lut.hpp"
#include "markerservo/classify/hsv_threshold.hpp"
#include "markerservo/config/config.hpp"
#include "markerservo/synth/footage.hpp"
#include "markerservo/synth/renderer.hpp"

namespace {

using markerservo::Colour;
using markerservo::HsvRange;

/// A frame of the tour scenario (board, hand, room with clutter) at 640x480, afternoon light.
cv::Mat synth_frame(const markerservo::Config& config) {
  const markerservo::Scenario scenario("tour", 1);
  const markerservo::Lighting lighting = markerservo::lighting_preset("afternoon");
  markerservo::RenderOptions options;
  options.supersample = 2;
  const markerservo::SceneRenderer renderer(config.camera, config.board, lighting, options, 1);
  double blur = 0;
  const double t = 30.0;
  return renderer.render(markerservo::shutter_states(scenario, config.camera, config.board, t,
                                                     lighting.exposure_time, blur),
                         0);
}

/// cv::inRange for one range; a hue range that wraps through 0 is two ranges united.
void in_range(const cv::Mat& hsv, const HsvRange& r, cv::Mat& mask, cv::Mat& scratch) {
  if (!r.wraps()) {
    cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi), mask);
    return;
  }
  cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(180, r.s_hi, r.v_hi), mask);
  cv::inRange(hsv, cv::Scalar(0, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi), scratch);
  cv::bitwise_or(mask, scratch, mask);
}

void set_pixels(benchmark::State& state, const cv::Mat& frame) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * frame.cols * frame.rows);
}

void bgr2hsv(benchmark::State& state, const cv::Mat& frame) {
  cv::Mat hsv;
  for (auto _ : state) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    benchmark::DoNotOptimize(hsv.data);
    benchmark::ClobberMemory();
  }
  set_pixels(state, frame);
}

void hsv_in_range(benchmark::State& state, const cv::Mat& frame,
                  const std::vector<Colour>& colours) {
  cv::Mat hsv;
  cv::Mat scratch;
  std::vector<cv::Mat> masks(colours.size());
  for (auto _ : state) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    for (std::size_t k = 0; k < colours.size(); ++k)
      in_range(hsv, colours[k].hsv, masks[k], scratch);
    benchmark::DoNotOptimize(masks.back().data);
    benchmark::ClobberMemory();
  }
  set_pixels(state, frame);
}

void thesis_masks(benchmark::State& state, const cv::Mat& frame,
                  const std::vector<Colour>& colours) {
  cv::Mat hsv;
  std::vector<cv::Mat> masks(colours.size());
  for (auto _ : state) {
    cv::cvtColor(frame, hsv, cv::COLOR_BGR2HSV);
    for (std::size_t k = 0; k < colours.size(); ++k) {
      masks[k] = markerservo::thesis_mask(hsv, colours[k].hsv);
    }
    benchmark::DoNotOptimize(masks.back().data);
    benchmark::ClobberMemory();
  }
  set_pixels(state, frame);
}

void colour_lut(benchmark::State& state, const cv::Mat& frame, const markerservo::ColourLut& lut) {
  const int step = static_cast<int>(state.range(0));
  cv::Mat classes;
  const cv::Rect whole(0, 0, frame.cols, frame.rows);
  for (auto _ : state) {
    lut.classify(frame, whole, step, classes);
    benchmark::DoNotOptimize(classes.data);
    benchmark::ClobberMemory();
  }
  set_pixels(state, frame);
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;

  const markerservo::Config config = markerservo::default_config();
  const cv::Mat frame = synth_frame(config);  // rendered on all cores, not timed
  const std::vector<Colour>& colours = config.board.colours;
  const markerservo::ColourLut lut(colours);
  cv::setNumThreads(1);  // every case on one core

  benchmark::RegisterBenchmark("bgr2hsv", bgr2hsv, frame);
  benchmark::RegisterBenchmark("bgr2hsv+inRange", hsv_in_range, frame, colours);
  benchmark::RegisterBenchmark("bgr2hsv+thesis_mask", thesis_masks, frame, colours);
  benchmark::RegisterBenchmark("colour_lut", colour_lut, frame, std::cref(lut))
      ->ArgName("step")
      ->Arg(1)
      ->Arg(2);
  benchmark::AddCustomContext("frame", "640x480 synth, tour at 30 s, afternoon, clutter");
  benchmark::AddCustomContext("opencv_threads", "1 (cv::setNumThreads(1))");
  std::string names;
  for (const Colour& c : colours) names += (names.empty() ? "" : ", ") + c.name;
  benchmark::AddCustomContext("colours", names);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
