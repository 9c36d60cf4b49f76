#include "markerservo/sinks/melfa_sink.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <numbers>

#include "markerservo/core/error.hpp"
#include "melfa_udp.hpp"

namespace markerservo {

struct MelfaSink::Io {
  detail::UdpSocket socket;
  detail::UdpAddress peer;
};

namespace {

using Clock = std::chrono::steady_clock;

void check_config(const MelfaConfig& c) {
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
  return fmt::format(
      "{} {}: {} sent, {} replies, {} missed, {} late, {} garbage, {} seeds, {} losses, "
      "tcount {}",
      name, to_string(s.state), s.sent, s.replies, s.missed, s.late, s.garbage, s.seeds, s.losses,
      s.tcount);
}

MelfaConfig melfa_config_from_spec(std::string_view spec, MelfaConfig base) {
  const auto fail = [&](std::string_view rule) {
    throw Error(fmt::format("--sink = {}: {}", spec, rule));
  };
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

MelfaSink::MelfaSink(const MelfaConfig& config)
    : config_(config), cycle_s_(config.cycle_ms / 1000.0) {
  check_config(config_);
  io_.reset(new Io{detail::UdpSocket(),
                   detail::resolve_ipv4(config_.host, config_.port, "sinks.melfa.host")});
  name_ = "melfa:" + io_->peer.text();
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
  const bool ok = io_->socket.send_to(bytes, io_->peer);
  const std::lock_guard lock(status_mutex_);
  ++status_.sent;
  return ok;
}

mxt::Packet MelfaSink::next_packet() {
  mxt::Packet p;
  p.recv_type = mxt::DataType::fb_pose;
  p.dat = std::monostate{};
  p.extra[0].type = mxt::DataType::fb_joint;
  p.extra[0].dat = mxt::Joint{};
  if (state_ == MelfaLinkState::streaming) {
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

void MelfaSink::on_reply(const mxt::Packet& reply) {
  const mxt::Data* fb_pose = mxt::find_block(reply, mxt::DataType::fb_pose);
  const mxt::Data* fb_joint = mxt::find_block(reply, mxt::DataType::fb_joint);
  const auto* pose = fb_pose ? std::get_if<mxt::Pose>(fb_pose) : nullptr;
  bool reseeded = false, refused = false;
  Eigen::Isometry3d feedback = Eigen::Isometry3d::Identity();
  if (pose != nullptr) {
    feedback = mxt::from_mxt_pose(*pose);
    if (state_ != MelfaLinkState::streaming) {
      seed(feedback, *pose);
      reseeded = true;
    }
  }
  bool moved = false, gimbal_hold = false;
  if (state_ == MelfaLinkState::streaming && step_next_) {
    const Vector6d twist = current_twist();
    if (!twist.isZero(0.0)) {
      // Target mode: one cycle of the latest twist per controller cycle (base frame, the
      // angular part about the TCP, applied on the left as a base-frame rotation).
      Eigen::Isometry3d next = target_;
      next.translation() += twist.head<3>() * cycle_s_;
      next.linear() = exp_so3(twist.tail<3>() * cycle_s_) * target_.linear();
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
      if (pose != nullptr) {
        const auto deviation = [&](const Eigen::Isometry3d& T) {
          return std::max(
              (feedback.translation() - T.translation()).norm() * 1000.0 / config_.max_deviation_mm,
              angle_between(feedback.linear(), T.linear()) * 180.0 / std::numbers::pi /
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
  }
  step_next_ = state_ == MelfaLinkState::streaming;

  const std::lock_guard lock(status_mutex_);
  ++status_.replies;
  status_.consecutive_missed = 0;
  status_.tcount = reply.tcount;
  status_.state = state_;
  if (pose != nullptr) {
    status_.has_feedback = true;
    status_.feedback = feedback;
  }
  if (const auto* j = fb_joint ? std::get_if<mxt::Joint>(fb_joint) : nullptr) {
    for (Eigen::Index i = 0; i < 6; ++i)
      status_.feedback_joints[i] = j->j[static_cast<std::size_t>(i)];
  }
  status_.seeds += reseeded ? 1 : 0;
  status_.deviations += refused ? 1 : 0;
  status_.moves += moved ? 1 : 0;
  status_.gimbal_holds += gimbal_hold ? 1 : 0;
  status_.target = target_;
}

void MelfaSink::on_miss() {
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
  (void)transmit(next_packet());
  Clock::time_point deadline = Clock::now() + timeout;
  while (!stopping_.load()) {
    const Clock::time_point now = Clock::now();
    if (now >= deadline) {
      on_miss();
      (void)transmit(next_packet());
      deadline = Clock::now() + timeout;
      continue;
    }
    // Short slices so stop() is answered promptly whatever the cycle.
    const auto wait = std::min<Clock::duration>(deadline - now, std::chrono::milliseconds(20));
    if (!io_->socket.wait_readable(wait)) continue;
    while (auto d = io_->socket.receive()) {
      if (!(d->from == io_->peer)) {
        const std::lock_guard lock(status_mutex_);
        ++status_.foreign;
        continue;
      }
      const mxt::Decoded decoded = mxt::decode(d->bytes, mxt::Direction::to_pc);
      if (decoded.status != mxt::DecodeStatus::ok) {
        const std::lock_guard lock(status_mutex_);
        ++status_.garbage;
        continue;
      }
      if (decoded.packet->ccount != ccount_) {
        // A reply to an earlier packet, already given up on: its feedback is stale.
        const std::lock_guard lock(status_mutex_);
        ++status_.late;
        continue;
      }
      on_reply(*decoded.packet);
      (void)transmit(next_packet());
      deadline = Clock::now() + timeout;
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
