#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "markerservo/core/sink.hpp"
#include "markerservo/core/sink_settings.hpp"
#include "markerservo/safety/limits_settings.hpp"

namespace markerservo {

/// The socket path that `sinks.spnav.socket` names: `auto` is
/// `$XDG_RUNTIME_DIR/markerservo-spnav.sock` (the user's own runtime directory), or, when
/// XDG_RUNTIME_DIR is not set, `spnav.sock` in the private directory
/// `${TMPDIR:-/tmp}/markerservo-UID`, which SpnavServer creates and checks with
/// ensure_private_directory (a file of a guessable name in /tmp itself could be squatted by
/// another local user). Any other value is returned unchanged.
[[nodiscard]] std::string resolve_spnav_socket(const std::string& socket);

/// Creates `dir` with mode 0700 when it does not exist, then checks with lstat that it is a
/// directory, not a symbolic link, owned by the current uid, with mode 0700 exactly.
/// Throws Error starting with `key` and naming the directory and what was wrong
/// ("... /tmp/markerservo-1000 has mode 0755; it must be ..."); creates no parents.
void ensure_private_directory(const std::string& dir, const std::string& key);

/// A space-mouse drop-in: a spacenavd-compatible server on an AF_UNIX stream socket, so
/// unmodified libspnav programs started with `SPNAV_SOCKET=PATH` receive the motion as if
/// from a space mouse (protocols 0 and 1; docs/sinks.md, "Space mouse"). The socket file is the
/// owner's only (0600). A thread of its own accepts clients and answers their requests at
/// once; send() only queues events and writes what the sockets take without waiting. A client
/// that does not read, breaks the protocol or hangs up is disconnected, never waited for.
class SpnavServer final : public Sink {
 public:
  /// Creates the socket at `config.socket` (resolved with resolve_spnav_socket; for `auto`
  /// without XDG_RUNTIME_DIR the private directory is created or refused first) and starts
  /// serving. `limits.linear_speed` [m/s] and `limits.angular_speed` [rad/s] read
  /// `config.full_scale` counts. A stale socket file at the path is replaced; throws Error
  /// when the path is too long, is not a socket, another server listens there, or the
  /// socket cannot be created.
  SpnavServer(const SpnavSinkSettings& config, const LimitsSettings& limits);
  ~SpnavServer() override;
  SpnavServer(const SpnavServer&) = delete;
  SpnavServer& operator=(const SpnavServer&) = delete;

  /// "spnav:PATH".
  [[nodiscard]] std::string name() const override;

  /// Queues one MOTION event per ready client while the twist is not zero, and one zero
  /// MOTION when it returns to zero (an invalid command counts as zero); sends nothing while
  /// at rest. Never blocks on a client.
  void send(const TwistCommand& command) override;

  /// A last zero MOTION to every client, then closes them and the socket and removes the
  /// socket file. Idempotent.
  void stop() override;

  /// Sends a button PRESS (pressed true) or RELEASE event to every ready client. Throws
  /// Error unless 0 <= button < 2 (the buttons DEV_NBUTTONS reports).
  void send_button(int button, bool pressed);

  /// The socket path in use.
  [[nodiscard]] const std::string& path() const;
  /// Clients connected now.
  [[nodiscard]] std::size_t clients() const;
  /// Clients accepted since start.
  [[nodiscard]] std::uint64_t accepted() const;
  /// Clients disconnected by the server: their queue was full (not reading) or they broke
  /// the protocol.
  [[nodiscard]] std::uint64_t dropped() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace markerservo
