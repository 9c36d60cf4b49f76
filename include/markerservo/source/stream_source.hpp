#pragma once

#include <memory>
#include <string>

#include "markerservo/source/frame_source.hpp"
#include "markerservo/source/stream_options.hpp"

namespace markerservo {

/// True when `spec` names a network stream or a pipeline: `rtsp://`, `rtsps://`, `http://`,
/// `https://` or `gst:`.
[[nodiscard]] bool is_stream_spec(const std::string& spec);

/// `text` with the password of every URL in it (`scheme://user:password@host`) and the values
/// of GStreamer's `user-pw=` and `proxy-pw=` replaced by "***", for messages.
[[nodiscard]] std::string hide_passwords(const std::string& text);

/// The wait before reconnection attempt `attempt` (1 for the first after a drop) [s]:
/// `first_s` doubling with each attempt, at most `max_s`.
[[nodiscard]] double reconnect_delay_s(int attempt, double first_s, double max_s);

/// Opens a live stream:
///  - `rtsp://`, `rtsps://`, `http://` (an IP camera's Motion JPEG, multipart/x-mixed-replace),
///    `https://` through OpenCV's FFmpeg backend, with `options`' open and read timeouts;
///  - `gst:PIPELINE` through OpenCV's GStreamer backend; a pipeline without an appsink gets
///    `! videoconvert ! appsink drop=true max-buffers=1` appended.
/// A thread reads the stream as fast as it comes and keeps only the newest frame, so next()
/// hands out the freshest one and a slow consumer never works through a backlog; a frame
/// that was never handed out is dropped when a newer one arrives. capture_time() is when the
/// frame arrived (a stream's own timestamps are on the sender's clock). A stream that drops
/// (it ends, a read fails or times out) is reopened with back-off (reconnect_delay_s), each
/// step said through options.report; meanwhile next() waits and hands out nothing (the
/// safety layer's watchdog halts the robot), frames from before the drop are never handed
/// out afterwards, and frames of another size than the first are skipped. The sequence ends
/// when interrupt() is called or the outage passes options.max_outage_s.
/// Throws Error (usage) beginning with the spec, its password hidden, when this OpenCV lacks
/// the backend, for an empty pipeline, bad options or a recorded video (a URL of a file,
/// which has a frame count: read as a stream it would lose frames and play again after its
/// end); Failure when the stream cannot be opened or delivers no frame within the timeouts.
[[nodiscard]] std::unique_ptr<FrameSource> open_stream_source(const std::string& spec,
                                                              const StreamOptions& options = {});

}  // namespace markerservo
