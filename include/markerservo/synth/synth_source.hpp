#pragma once

#include <memory>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/source/frame_source.hpp"

namespace markerservo {

/// Opens `synth:SCENARIO[:LIGHTING[:SEED]]` (lighting afternoon and seed 1 by default):
/// frames rendered on the fly at 30 fps for `config`'s camera and board, as `synth` renders
/// them, each with its ground truth (FrameSource::truth). Throws Error naming the spec for an
/// unknown scenario or lighting, or a seed that is not a non-negative integer.
[[nodiscard]] std::unique_ptr<FrameSource> open_synth_source(
    const std::string& spec, const Config& config = default_config());

/// What the program's `--input` takes: a `synth:` spec (open_synth_source) or any source
/// open_source opens (a camera, a video, a folder or a pattern of images).
[[nodiscard]] std::unique_ptr<FrameSource> open_input(const std::string& spec,
                                                      const Config& config = default_config(),
                                                      const CaptureOptions& capture = {});

}  // namespace markerservo
