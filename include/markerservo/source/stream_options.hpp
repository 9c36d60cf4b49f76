#pragma once

#include <functional>
#include <string>

namespace markerservo {

/// How a network stream or a GStreamer pipeline (`rtsp://`, `http://`, `gst:` ...) is read
/// and reconnected, see open_stream_source.
struct StreamOptions {
  /// Longest wait for a stream to open (FFmpeg; a GStreamer pipeline's own elements time
  /// out) [s].
  double open_timeout_s = 5;
  /// A stream that delivers no frame for this long has dropped (FFmpeg) [s].
  double read_timeout_s = 2;
  /// Wait before the first reconnection attempt after a drop [s]; it doubles after every
  /// failed attempt up to backoff_max_s.
  double backoff_first_s = 0.25;
  /// Longest wait between reconnection attempts [s].
  double backoff_max_s = 4;
  /// The sequence ends when the stream has been down this long [s]; 0: it is reconnected
  /// until the source is interrupted (the user stops).
  double max_outage_s = 0;
  /// Called with a message at every drop, failed attempt, reconnection and end, on the
  /// reader's thread ("rtsp://cam/live: dropped (no frame for 2.0 s); reconnecting in
  /// 0.25 s"); its URL's password is hidden. Empty: no messages.
  std::function<void(const std::string&)> report;
};

}  // namespace markerservo
