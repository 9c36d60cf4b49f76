#include "markerservo/sinks/melfa_sink.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/kinematics/arm_kinematics.hpp"
#include "markerservo/safety/safety_filter.hpp"
#include "melfa_udp.hpp"

namespace markerservo {

struct MelfaSink::Io {
  detail::UdpSocket socket;
  detail::UdpAddress peer;
};

namespace {

using Clock = std::chrono::steady_clock;

// Replies needed before the measured cycle means anything, and the allowed mismatch.
constexpr std::size_t kMinIntervals = 16;
constexpr double kCycleTolerance = 0.2;

void check_limits(const LimitsSettings& l) {
  const auto check = [](const char* key, double v) {
    if (!std::isfinite(v) || v <= 0) {
      throw Error(fmt::format("limits.{} = {}: must be a finite number > 0", key, v));
    }
  };
  check("linear_speed", l.linear_speed);
  check("angular_speed", l.angular_speed);
}

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

void check_config(const MelfaSinkSettings& c) {
  const auto bad = [](const char* key, double v, const char* rule) {
    throw Error(fmt::format("sinks.melfa.{} = {}: {}", key, v, rule));
  };
  if (c.port < 1 || c.port > 65535) bad("port", c.port, "must be an integer in [1, 65535]");
  if (!(c.cycle_ms >= 1 && c.cycle_ms <= 50))
    bad("cycle_ms", c.cycle_ms, "must be a number in [1, 50]");
  if (!(c.reply_timeout_cycles >= 1 && c.reply_timeout_cycles <= 100)) {
    bad("reply_timeout_cycles", c.reply_timeout_cycles, "must be a number in [1, 100]");
  }
  if (c.max_missed < 1) bad("max_missed", c.max_missed, "must be an integer in [1, 10000]");
  if (!(c.command_timeout_ms >= 1 && c.command_timeout_ms <= 10000)) {
    bad("command_timeout_ms", c.command_timeout_ms, "must be a number in [1, 10000]");
  }
  if (!(c.max_deviation_mm > 0 && c.max_deviation_mm <= 1000)) {
    bad("max_deviation_mm", c.max_deviation_mm, "must be a number in (0, 1000]");
  }
  if (!(c.max_deviation_deg > 0 && c.max_deviation_deg <= 180)) {
    bad("max_deviation_deg", c.max_deviation_deg, "must be a number in (0, 180]");
  }
}

double angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

}  // namespace

std::string_view to_string(MelfaLinkState s) {
  switch (s) {
    case MelfaLinkState::connecting:
      return "connecting";
    case MelfaLinkState::streaming:
      return "streaming";
    case MelfaLinkState::lost:
      return "lost";
    case MelfaLinkState::stopped:
      return "stopped";
  }
  return "unknown";
}

std::string describe(const MelfaStatus& s, std::string_view name) {
  std::string out = fmt::format(
      "{} {}: {} sent, {} replies, {} missed, {} late, {} garbage, {} seeds, {} losses, "
      "tcount {}",
      name, to_string(s.state), s.sent, s.replies, s.missed, s.late, s.garbage, s.seeds, s.losses,
      s.tcount);
  if (s.measured_cycle_ms > 0)
    out += fmt::format(", measured cycle {:.2f} ms", s.measured_cycle_ms);
  if (s.speed_capped > 0) out += fmt::format(", {} steps cut to the limits", s.speed_capped);
  if (s.out_of_reach > 0) out += fmt::format(", {} feedback poses out of reach", s.out_of_reach);
  return out;
}

MelfaSinkSettings melfa_config_from_spec(std::string_view spec, MelfaSinkSettings base) {
  const auto fail = [&](std::string_view rule) { throw Error(fmt::format("{}: {}", spec, rule)); };
  if (spec.substr(0, 5) != "melfa" || (spec.size() > 5 && spec[5] != ':')) {
    fail("must be melfa, melfa:HOST or melfa:HOST:PORT");
  }
  if (spec.size() <= 6) return base;
  std::string_view rest = spec.substr(6);
  const std::size_t colon = rest.rfind(':');
  if (colon != std::string_view::npos) {
    const std::string_view port = rest.substr(colon + 1);
    int value = 0;
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
    if (ec != std::errc{} || end != port.data() + port.size() || value < 1 || value > 65535) {
      fail("PORT must be an integer in [1, 65535]");
    }
    base.port = value;
    rest = rest.substr(0, colon);
  }
  if (rest.empty()) fail("HOST must not be empty");
  base.host = std::string(rest);
  return base;
}

MelfaSink::MelfaSink(const MelfaSinkSettings& config, const LimitsSettings& limits)
    : config_(config), limits_(limits), cycle_s_(config.cycle_ms / 1000.0) {
  check_config(config_);
  check_limits(limits_);
  io_.reset(new Io{detail::UdpSocket(),
                   detail::resolve_ipv4(config_.host, config_.port, "sinks.melfa.host")});
  // Connected: the kernel drops datagrams from any other address.
  io_->socket.connect(io_->peer, "sinks.melfa.host");
  name_ = "melfa:" + io_->peer.text();
  // A random start, so a spoofed reply must guess the number of the packet it answers.
  std::random_device entropy;
  ccount_ = static_cast<std::uint32_t>(entropy());
  thread_ = std::thread([this] { run(); });
}

MelfaSink::~MelfaSink() { stop(); }

std::string MelfaSink::name() const { return name_; }

void MelfaSink::send(const TwistCommand& command) {
  if (stopping_.load()) return;
  const std::lock_guard lock(command_mutex_);
  latest_.command = command;
  latest_.received = Clock::now();
  latest_.has = true;
}

void MelfaSink::stop() {
  const std::lock_guard lock(stop_mutex_);
  if (stopped_) return;
  stopped_ = true;
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
}

MelfaStatus MelfaSink::status() const {
  const std::lock_guard lock(status_mutex_);
  return status_;
}

Vector6d MelfaSink::current_twist() {
  const std::lock_guard lock(command_mutex_);
  const double age_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - latest_.received).count();
  if (!latest_.has || !latest_.command.valid || !latest_.command.twist.allFinite() ||
      age_ms > config_.command_timeout_ms) {
    return Vector6d::Zero();
  }
  return latest_.command.twist;
}

bool MelfaSink::transmit(const mxt::Packet& p) {
  const auto bytes = mxt::encode(p, mxt::Direction::to_controller);
  const bool ok = io_->socket.send(bytes);
  if (p.command == mxt::Command::move) {
    // Every MOVE, stepped or held, starts the time of the next step: time spent holding
    // (after a seed or a miss) is never made up by a longer step. Read after the send, so a
    // step never covers the time this one spent before reaching the wire (a thread preempted
    // here would otherwise make the next step longer than the gap the controller sees).
    last_move_at_ = Clock::now();
  }
  const std::lock_guard lock(status_mutex_);
  ++status_.sent;
  return ok;
}

void MelfaSink::step_target(Clock::time_point now) {
  // The time that really passed since the previous MOVE, bounded by the reply timeout (a
  // longer gap was a miss, which holds); the controller's cycle does not enter.
  const double dt =
      std::clamp(seconds(now - last_move_at_), 0.0, config_.reply_timeout_cycles * cycle_s_);
  const Vector6d wanted = current_twist();
  bool moved = false, refused = false, gimbal_hold = false, capped = false;
  if (!wanted.isZero(0.0) && dt > 0) {
    Vector6d twist;
    twist.head<3>() = limit_norm(wanted.head<3>(), limits_.linear_speed);
    twist.tail<3>() = limit_norm(wanted.tail<3>(), limits_.angular_speed);
    capped = twist != wanted;
    // Target mode: the twist over dt (base frame, the angular part about the TCP, applied on
    // the left as a base-frame rotation).
    Eigen::Isometry3d next = target_;
    next.translation() += twist.head<3>() * dt;
    next.linear() = exp_so3(twist.tail<3>() * dt) * target_.linear();
    Eigen::Vector3d abc = mxt::xyz_from_rotation(next.linear(), target_abc_);
    // Near b = +-90 deg the angles a and c swing wildly for a small turn; refuse a turn
    // further into that band rather than send such angles (translation continues).
    const double cos_new = std::abs(std::cos(abc.y()));
    const double cos_old = std::abs(std::cos(target_abc_.y()));
    if (cos_new < 0.02 && cos_new < cos_old) {
      gimbal_hold = true;
      next.linear() = target_.linear();
      abc = target_abc_;
    }
    // No windup: a robot that does not follow (out of reach, held by its controller) keeps
    // the target within max_deviation of its feedback; steps back toward it are taken.
    if (feedback_) {
      const auto deviation = [&](const Eigen::Isometry3d& T) {
        return std::max(
            (feedback_->translation() - T.translation()).norm() * 1000.0 / config_.max_deviation_mm,
            angle_between(feedback_->linear(), T.linear()) * 180.0 / std::numbers::pi /
                config_.max_deviation_deg);
      };
      const double before = deviation(target_), after = deviation(next);
      refused = after > 1.0 && after > before;
    }
    if (!refused) {
      target_ = next;
      target_abc_ = abc;
      moved = true;
    }
  }
  const std::lock_guard lock(status_mutex_);
  status_.deviations += refused ? 1 : 0;
  status_.moves += moved ? 1 : 0;
  status_.gimbal_holds += gimbal_hold ? 1 : 0;
  status_.speed_capped += capped && moved ? 1 : 0;
  status_.target = target_;
}

mxt::Packet MelfaSink::next_packet(Clock::time_point now) {
  mxt::Packet p;
  p.recv_type = mxt::DataType::fb_pose;
  p.dat = std::monostate{};
  p.extra[0].type = mxt::DataType::fb_joint;
  p.extra[0].dat = mxt::Joint{};
  if (state_ == MelfaLinkState::streaming) {
    if (step_next_) step_target(now);
    p.command = mxt::Command::move;
    p.send_type = mxt::DataType::pose;
    p.dat = mxt::to_mxt_pose(target_, target_abc_, target_flags_);
  } else {
    p.command = mxt::Command::null;
    p.send_type = mxt::DataType::none;
  }
  p.ccount = ++ccount_;
  return p;
}

void MelfaSink::seed(const Eigen::Isometry3d& feedback, const mxt::Pose& flags) {
  target_ = feedback;
  // The controller's own angles, so the first MOVE repeats them exactly.
  target_abc_ = Eigen::Vector3d(flags.a, flags.b, flags.c);
  target_flags_ = flags;
  step_next_ = false;
  state_ = MelfaLinkState::streaming;
}

void MelfaSink::note_reply_interval(Clock::time_point now) {
  const std::optional<Clock::time_point> previous = last_reply_at_;
  last_reply_at_ = now;
  if (!previous) return;
  reply_intervals_s_[reply_intervals_ % reply_intervals_s_.size()] = seconds(now - *previous);
  ++reply_intervals_;
  if (reply_intervals_ < kMinIntervals) return;
  const std::size_t n = std::min(reply_intervals_, reply_intervals_s_.size());
  std::array<double, 64> sorted = reply_intervals_s_;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2),
                   sorted.begin() + static_cast<std::ptrdiff_t>(n));
  const double median_ms = sorted[n / 2] * 1000.0;
  const std::lock_guard lock(status_mutex_);
  status_.measured_cycle_ms = median_ms;
  if (!status_.cycle_mismatch &&
      std::abs(median_ms - config_.cycle_ms) > kCycleTolerance * config_.cycle_ms) {
    status_.cycle_mismatch = true;
    status_.cycle_message = fmt::format(
        "the controller answers every {:.2f} ms (median of {} replies), sinks.melfa.cycle_ms "
        "is {} ms: more than 20 % apart. Speed is still held (steps follow the time that "
        "passed), but timeouts and pacing assume cycle_ms: set it to the controller's cycle "
        "(7.11 CR750/CR800-Q, 3.5 CR800-R/D)",
        median_ms, n, config_.cycle_ms);
  }
}

void MelfaSink::on_reply(const mxt::Packet& reply, Clock::time_point now) {
  note_reply_interval(now);
  const mxt::Data* fb_pose = mxt::find_block(reply, mxt::DataType::fb_pose);
  const mxt::Data* fb_joint = mxt::find_block(reply, mxt::DataType::fb_joint);
  const auto* pose = fb_pose ? std::get_if<mxt::Pose>(fb_pose) : nullptr;
  bool reseeded = false, out_of_reach = false;
  feedback_.reset();
  if (pose != nullptr) {
    const Eigen::Isometry3d feedback = mxt::from_mxt_pose(*pose);
    static const ArmKinematics arm = ArmKinematics::rv6s();
    if (!feedback.matrix().allFinite() ||
        !arm.within_reach(feedback.translation(), kToolAllowance_m)) {
      // A pose no RV-6S can take: never seed from it, never step against it.
      out_of_reach = true;
    } else {
      feedback_ = feedback;
      if (state_ != MelfaLinkState::streaming) {
        seed(feedback, *pose);
        reseeded = true;
      }
    }
  }
  // The next MOVE steps unless it repeats a fresh seed, or the feedback was refused.
  step_next_ = state_ == MelfaLinkState::streaming && !reseeded && !out_of_reach;

  const std::lock_guard lock(status_mutex_);
  ++status_.replies;
  status_.consecutive_missed = 0;
  status_.tcount = reply.tcount;
  status_.state = state_;
  if (feedback_) {
    status_.has_feedback = true;
    status_.feedback = *feedback_;
  }
  if (const auto* j = fb_joint ? std::get_if<mxt::Joint>(fb_joint) : nullptr) {
    for (Eigen::Index i = 0; i < 6; ++i)
      status_.feedback_joints[i] = j->j[static_cast<std::size_t>(i)];
  }
  status_.seeds += reseeded ? 1 : 0;
  status_.out_of_reach += out_of_reach ? 1 : 0;
  status_.target = target_;
}

void MelfaSink::on_miss() {
  // The interval across a miss is not a cycle.
  last_reply_at_.reset();
  const std::lock_guard lock(status_mutex_);
  ++status_.missed;
  ++status_.consecutive_missed;
  // A miss holds the target (the next MOVE repeats it); many in a row stop the motion.
  step_next_ = false;
  if (state_ == MelfaLinkState::streaming && status_.consecutive_missed >= config_.max_missed) {
    state_ = MelfaLinkState::lost;
    ++status_.losses;
  }
  status_.state = state_;
}

void MelfaSink::run() {
  const auto timeout = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.reply_timeout_cycles * cycle_s_));
  // Never two packets closer than a quarter cycle, however fast the replies come.
  const auto min_gap =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cycle_s_ / 4));
  Clock::time_point last_send = Clock::now();
  (void)transmit(next_packet(last_send));
  Clock::time_point deadline = last_send + timeout;
  bool answered = false;      // the reply came: the next packet is due at send_at
  Clock::time_point send_at;  // (an optional here trips GCC's maybe-uninitialized)
  while (!stopping_.load()) {
    Clock::time_point now = Clock::now();
    if (answered && now >= send_at) {
      answered = false;
      last_send = now;
      (void)transmit(next_packet(now));
      deadline = now + timeout;
      continue;
    }
    if (!answered && now >= deadline) {
      on_miss();
      last_send = now;
      (void)transmit(next_packet(now));
      deadline = now + timeout;
      continue;
    }
    // Short slices so stop() is answered promptly whatever the cycle.
    const Clock::time_point wake = answered ? send_at : deadline;
    const auto wait = std::min<Clock::duration>(wake - now, std::chrono::milliseconds(20));
    if (!io_->socket.wait_readable(wait)) continue;
    // The socket is connected: only the controller's datagrams arrive.
    while (auto d = io_->socket.receive()) {
      const mxt::Decoded decoded = mxt::decode(d->bytes, mxt::Direction::to_pc);
      if (decoded.status != mxt::DecodeStatus::ok) {
        const std::lock_guard lock(status_mutex_);
        ++status_.garbage;
        continue;
      }
      if (decoded.packet->ccount != ccount_ || answered) {
        // A reply to an earlier packet, already given up on (or answered): its feedback is
        // stale.
        const std::lock_guard lock(status_mutex_);
        ++status_.late;
        continue;
      }
      now = Clock::now();
      on_reply(*decoded.packet, now);
      answered = true;
      send_at = std::max(now, last_send + min_gap);
    }
  }
  mxt::Packet end;
  end.command = mxt::Command::end;
  end.ccount = ++ccount_;
  (void)transmit(end);
  state_ = MelfaLinkState::stopped;
  const std::lock_guard lock(status_mutex_);
  status_.state = state_;
}

}  // namespace markerservo
