#include "markerservo/robot/melfa_sim.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <numbers>

#include "../sinks/melfa_udp.hpp"
#include "markerservo/core/error.hpp"

namespace markerservo {

using Clock = std::chrono::steady_clock;

struct MelfaSim::Pending {
  Clock::time_point due;
  std::array<std::uint8_t, mxt::kPacketSize> bytes;
  std::size_t size;  // < kPacketSize for the short garbage datagram
  detail::UdpAddress to;
};

struct MelfaSim::Io {
  detail::UdpSocket socket;
  // Owned by the thread: the latest valid packet of this cycle and its sender.
  std::optional<mxt::Packet> inbox;
  double inbox_time_s = 0;  // when it arrived [s]
  detail::UdpAddress inbox_from;
  std::optional<detail::UdpAddress> peer;
  std::deque<Pending> pending;
};

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// The pose's structure flag as the simulator reports it: constant (posture not modelled).
constexpr std::uint32_t kSimFlag1 = 7;

Vector6d clamp_to_limits(const ArmKinematics& k, const Vector6d& q, bool* clamped) {
  Vector6d out = q;
  for (std::size_t i = 0; i < 6; ++i) {
    const auto e = static_cast<Eigen::Index>(i);
    const DhJoint& j = k.joints()[i];
    const double c = std::clamp(q[e], j.q_min, j.q_max);
    if (c != q[e] && clamped) *clamped = true;
    out[e] = c;
  }
  return out;
}

}  // namespace

std::string_view to_string(MelfaSimState s) {
  switch (s) {
    case MelfaSimState::waiting:
      return "waiting";
    case MelfaSimState::streaming:
      return "streaming";
    case MelfaSimState::error:
      return "error";
    case MelfaSimState::ended:
      return "ended";
  }
  return "unknown";
}

std::string_view to_string(MelfaSimError e) {
  switch (e) {
    case MelfaSimError::none:
      return "none";
    case MelfaSimError::timeout:
      return "timeout";
    case MelfaSimError::target_jump:
      return "target_jump";
  }
  return "unknown";
}

MelfaSim::MelfaSim(const MelfaSimOptions& options)
    : options_(options), kinematics_(ArmKinematics::rv6s()), cycle_s_(options.cycle_ms / 1000.0) {
  const auto bad = [](const char* key, double v, const char* rule) {
    throw Error(fmt::format("melfa-sim {} = {}: {}", key, v, rule));
  };
  if (!(options.cycle_ms > 0 && options.cycle_ms <= 100))
    bad("cycle_ms", options.cycle_ms, "must be a number in (0, 100]");
  if (!(options.filter_ms >= 0 && options.filter_ms <= 1000))
    bad("filter_ms", options.filter_ms, "must be a number in [0, 1000]");
  if (options.error_after_missed < 1)
    bad("error_after_missed", options.error_after_missed, "must be an integer >= 1");
  if (!(options.max_step_mm > 0)) bad("max_step_mm", options.max_step_mm, "must be > 0");
  if (!(options.max_step_deg > 0)) bad("max_step_deg", options.max_step_deg, "must be > 0");
  if (!(options.reply_delay_ms >= 0 && options.reply_delay_ms <= 10000))
    bad("reply_delay_ms", options.reply_delay_ms, "must be a number in [0, 10000]");
  if (options.drop_every < 0) bad("drop_every", options.drop_every, "must be >= 0");
  if (options.garbage_every < 0) bad("garbage_every", options.garbage_every, "must be >= 0");
  if (!options.q_home.allFinite() || !kinematics_.within_limits(options.q_home)) {
    throw Error("melfa-sim q_home: must lie within the RV-6S joint limits");
  }
  q_cmd_ = q_filtered_ = q_ = options.q_home;
  target_ = kinematics_.T_base_tool(q_);
  target_abc_ = fb_abc_ = f_abc_ = mxt::xyz_from_rotation(target_.linear());
  delay_ms_ = options.reply_delay_ms;
  drop_every_ = options.drop_every;
  io_.reset(
      new Io{detail::UdpSocket(detail::resolve_ipv4(options.host, options.port, "melfa-sim host")),
             std::nullopt,
             0.0,
             {},
             std::nullopt,
             {}});
  port_ = io_->socket.local().port();
  io_->socket.enable_timestamps();  // receive times of the MOVE log, free of this thread's lag
  thread_ = std::thread([this] { run(); });
}

MelfaSim::~MelfaSim() { stop(); }

void MelfaSim::stop() {
  const std::lock_guard lock(stop_mutex_);
  if (stopped_) return;
  stopped_ = true;
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
  io_.reset();  // closes the socket: the port is free for a restarted simulator
}

void MelfaSim::restart() {
  const std::lock_guard lock(mutex_);
  state_ = MelfaSimState::waiting;
  error_ = MelfaSimError::none;
  stats_.consecutive_missed = 0;
  q_cmd_ = q_filtered_ = q_;  // the program restarts where the arm stands
  io_->peer.reset();          // and serves the first PC that speaks
  target_ = kinematics_.T_base_tool(q_);
  target_abc_ = mxt::xyz_from_rotation(target_.linear(), fb_abc_);
}

void MelfaSim::set_reply_delay_ms(double delay_ms) {
  const std::lock_guard lock(mutex_);
  delay_ms_ = std::max(0.0, delay_ms);
}

void MelfaSim::set_drop_every(int n) {
  const std::lock_guard lock(mutex_);
  drop_every_ = std::max(0, n);
}

void MelfaSim::set_drop_all(bool drop_all) {
  const std::lock_guard lock(mutex_);
  drop_all_ = drop_all;
}

MelfaSimState MelfaSim::state() const {
  const std::lock_guard lock(mutex_);
  return state_;
}

MelfaSimError MelfaSim::error() const {
  const std::lock_guard lock(mutex_);
  return error_;
}

MelfaSimStats MelfaSim::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

Vector6d MelfaSim::q() const {
  const std::lock_guard lock(mutex_);
  return q_;
}

Eigen::Isometry3d MelfaSim::tool_pose() const {
  const std::lock_guard lock(mutex_);
  return kinematics_.T_base_tool(q_);
}

Eigen::Isometry3d MelfaSim::target_pose() const {
  const std::lock_guard lock(mutex_);
  return target_;
}

std::vector<MelfaSimSample> MelfaSim::path() const {
  const std::lock_guard lock(mutex_);
  return path_;
}

std::vector<MelfaSimMove> MelfaSim::moves() const {
  const std::lock_guard lock(mutex_);
  return moves_;
}

std::vector<std::string> MelfaSim::warnings() const {
  const std::lock_guard lock(mutex_);
  return warnings_;
}

void MelfaSim::warn(std::string message) {
  ++stats_.garbage;
  if (warnings_.size() < 50) warnings_.push_back(std::move(message));
}

void MelfaSim::take(const std::vector<std::uint8_t>& bytes, const detail::UdpAddress& from,
                    double time_s) {
  const mxt::Decoded d = mxt::decode(bytes, mxt::Direction::to_controller);
  const std::lock_guard lock(mutex_);
  if (io_->peer && !(from == *io_->peer)) {
    // The controller program opened one PC address; anyone else is not heard.
    if (stats_.foreign++ == 0 && warnings_.size() < 50) {
      warnings_.push_back(fmt::format("ignoring {}: serving only {}, the first peer", from.text(),
                                      io_->peer->text()));
    }
    return;
  }
  if (d.status != mxt::DecodeStatus::ok) {
    warn(fmt::format("ignored {} bytes from {}: {}", bytes.size(), from.text(),
                     to_string(d.status)));
    return;
  }
  const mxt::Packet& p = *d.packet;
  if (p.command == mxt::Command::move && p.send_type != mxt::DataType::pose &&
      p.send_type != mxt::DataType::joint) {
    warn(fmt::format("ignored a MOVE from {}: SendType {} is not POSE (1) or JOINT (2)",
                     from.text(), static_cast<int>(p.send_type)));
    return;
  }
  if (state_ == MelfaSimState::error || state_ == MelfaSimState::ended) {
    ++stats_.ignored;
    return;
  }
  if (!io_->peer) io_->peer = from;
  io_->inbox_from = from;
  if (options_.reply_immediately) {
    handle(p, time_s);
    answered_this_cycle_ = true;
    if (state_ != MelfaSimState::error) reply(p);
    return;
  }
  if (io_->inbox) ++stats_.superseded;
  io_->inbox = p;
  io_->inbox_time_s = time_s;
}

void MelfaSim::handle(const mxt::Packet& p, double time_s) {
  ++stats_.packets;
  stats_.consecutive_missed = 0;
  if (state_ == MelfaSimState::waiting) state_ = MelfaSimState::streaming;
  if (p.command == mxt::Command::move) {
    const std::uint64_t before = stats_.moves;
    apply_move(p);
    if (stats_.moves > before && moves_.size() < options_.max_path_samples) {
      moves_.push_back({time_s, target_.translation()});
    }
  }
  if (p.command == mxt::Command::end) state_ = MelfaSimState::ended;
}

void MelfaSim::apply_move(const mxt::Packet& p) {
  Vector6d q_goal = q_cmd_;
  Eigen::Isometry3d goal = target_;
  if (const auto* pose = std::get_if<mxt::Pose>(&p.dat)) {
    goal = mxt::from_mxt_pose(*pose);
    const double step_mm = (goal.translation() - target_.translation()).norm() * 1000.0;
    const double step_deg =
        Eigen::AngleAxisd(target_.linear().transpose() * goal.linear()).angle() / kDeg;
    if (step_mm > options_.max_step_mm || step_deg > options_.max_step_deg) {
      state_ = MelfaSimState::error;
      error_ = MelfaSimError::target_jump;
      return;
    }
    // Numeric IK from the last solution: damped least squares on the pose error.
    Vector6d q = q_cmd_;
    // Iterated full steps need the strong damping: a step near a singularity is not bounded
    // by joint speeds here.
    ResolvedRateOptions dls;
    dls.damping_max = 0.05;
    double residual_m = 0;
    for (int it = 0; it < 30; ++it) {
      const Eigen::Isometry3d T = kinematics_.T_base_tool(q);
      Vector6d e;
      e.head<3>() = goal.translation() - T.translation();
      e.tail<3>() = log_so3(goal.linear() * T.linear().transpose());
      residual_m = e.head<3>().norm();
      if (residual_m < 1e-9 && e.tail<3>().norm() < 1e-9) break;
      q += damped_least_squares(kinematics_.jacobian(q), e, dls).q_dot;
    }
    stats_.ik_residual_max_mm = std::max(stats_.ik_residual_max_mm, residual_m * 1000.0);
    q_goal = q;
    target_abc_ = Eigen::Vector3d(pose->a, pose->b, pose->c);
  } else if (const auto* joint = std::get_if<mxt::Joint>(&p.dat)) {
    for (std::size_t i = 0; i < 6; ++i) q_goal[static_cast<Eigen::Index>(i)] = joint->j[i];
    if ((q_goal - q_cmd_).cwiseAbs().maxCoeff() > options_.max_step_deg * kDeg) {
      state_ = MelfaSimState::error;
      error_ = MelfaSimError::target_jump;
      return;
    }
  }
  bool clamped = false;
  q_cmd_ = clamp_to_limits(kinematics_, q_goal, &clamped);
  if (clamped) ++stats_.limit_hits;
  // The accepted target is what the clamped joints reach.
  target_ =
      clamped || std::holds_alternative<mxt::Joint>(p.dat) ? kinematics_.T_base_tool(q_cmd_) : goal;
  if (std::holds_alternative<mxt::Joint>(p.dat) || clamped) {
    target_abc_ = mxt::xyz_from_rotation(target_.linear(), target_abc_);
  }
  ++stats_.moves;
}

void MelfaSim::step_dynamics() {
  // The Mxt filter as a first-order lag on the joint targets (time constant filter_ms).
  const double alpha =
      options_.filter_ms > 0 ? 1.0 - std::exp(-options_.cycle_ms / options_.filter_ms) : 1.0;
  q_filtered_ += alpha * (q_cmd_ - q_filtered_);
  // Joint speed limits scale the whole step, keeping the direction.
  const Vector6d step = q_filtered_ - q_;
  double scale = 1.0;
  for (std::size_t i = 0; i < 6; ++i) {
    const double limit = kinematics_.joints()[i].q_dot_max * cycle_s_;
    const double s = std::abs(step[static_cast<Eigen::Index>(i)]);
    if (s > limit) scale = std::min(scale, limit / s);
  }
  if (scale < 1.0) ++stats_.speed_limited;
  q_ = clamp_to_limits(kinematics_, q_ + scale * step, nullptr);
}

mxt::Data MelfaSim::feedback(mxt::DataType t) {
  using mxt::DataType;
  const auto joint_of = [](const Vector6d& q) {
    mxt::Joint j;
    for (std::size_t i = 0; i < 6; ++i)
      j.j[i] = static_cast<float>(q[static_cast<Eigen::Index>(i)]);
    return j;
  };
  const auto pose_of = [](const Eigen::Isometry3d& T, Eigen::Vector3d& abc) {
    mxt::Pose p = mxt::to_mxt_pose(T, abc);
    abc = Eigen::Vector3d(p.a, p.b, p.c);
    p.sflg1 = kSimFlag1;
    return p;
  };
  switch (t) {
    case DataType::pose:
      return pose_of(target_, target_abc_);
    case DataType::joint:
      return joint_of(q_cmd_);
    case DataType::fpose:
      return pose_of(kinematics_.T_base_tool(q_filtered_), f_abc_);
    case DataType::fjoint:
      return joint_of(q_filtered_);
    case DataType::fb_pose:
      return pose_of(kinematics_.T_base_tool(q_), fb_abc_);
    case DataType::fb_joint:
      return joint_of(q_);
    default:
      return std::monostate{};  // pulses and currents: not simulated
  }
}

void MelfaSim::reply(const mxt::Packet& request) {
  using mxt::DataType;
  // Types the simulator does not model (pulses, currents) come back as none.
  const auto served = [](DataType t) {
    return t == DataType::pose || t == DataType::joint || t == DataType::fpose ||
                   t == DataType::fjoint || t == DataType::fb_pose || t == DataType::fb_joint
               ? t
               : DataType::none;
  };
  mxt::Packet r;
  r.command = request.command;
  r.send_type = request.send_type;
  r.recv_type = served(request.recv_type);
  r.dat = feedback(r.recv_type);
  for (std::size_t i = 0; i < 3; ++i) {
    r.extra[i].type = served(request.extra[i].type);
    r.extra[i].dat = feedback(r.extra[i].type);
  }
  r.send_io_type = request.send_io_type;
  r.recv_io_type = request.recv_io_type;
  r.bit_top = request.bit_top;
  r.bit_mask = request.bit_mask;
  r.tcount = tcount_;
  r.ccount = request.ccount;

  ++stats_.replies;
  if (drop_all_ ||
      (drop_every_ > 0 && stats_.replies % static_cast<std::uint64_t>(drop_every_) == 0)) {
    ++stats_.dropped;
    return;
  }
  const Clock::time_point due =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double, std::milli>(delay_ms_));
  if (options_.garbage_every > 0 &&
      stats_.replies % static_cast<std::uint64_t>(options_.garbage_every) == 0) {
    // A short datagram and a full-size one with a bad command code, before the real reply.
    Pending shorter{due, {}, 100, io_->inbox_from};
    shorter.bytes.fill(0xab);
    Pending bad{due, mxt::encode(r, mxt::Direction::to_pc), mxt::kPacketSize, io_->inbox_from};
    bad.bytes[0] = 7;
    io_->pending.push_back(shorter);
    io_->pending.push_back(bad);
  }
  io_->pending.push_back(
      {due, mxt::encode(r, mxt::Direction::to_pc), mxt::kPacketSize, io_->inbox_from});
}

void MelfaSim::tick(double time_s) {
  const std::lock_guard lock(mutex_);
  ++stats_.cycles;
  std::optional<mxt::Packet> packet = std::move(io_->inbox);
  io_->inbox.reset();
  if (packet) {
    handle(*packet, io_->inbox_time_s);
  } else if (state_ == MelfaSimState::streaming && !answered_this_cycle_) {
    // Hold the last target; a controller that hears nothing for long stops with an error.
    ++stats_.missed;
    ++stats_.consecutive_missed;
    if (tcount_ < 0xffff) ++tcount_;
    if (stats_.consecutive_missed >= options_.error_after_missed) {
      state_ = MelfaSimState::error;
      error_ = MelfaSimError::timeout;
    }
  }
  answered_this_cycle_ = false;
  step_dynamics();
  // A packet that put the controller in error gets no reply; END gets its last one.
  if (packet && state_ != MelfaSimState::error) reply(*packet);
  if (path_.size() < options_.max_path_samples) {
    const Eigen::Isometry3d T = kinematics_.T_base_tool(q_);
    path_.push_back({time_s, target_.translation(), T.translation(),
                     mxt::xyz_from_rotation(T.linear(), fb_abc_), q_, state_});
  }
}

void MelfaSim::run() {
  const Clock::time_point start = Clock::now();
  const auto cycle =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(cycle_s_));
  Clock::time_point next_tick = start + cycle;
  while (!stopping_.load()) {
    Clock::time_point now = Clock::now();
    if (now >= next_tick) {
      tick(std::chrono::duration<double>(now - start).count());
      next_tick += cycle;
      if (next_tick + cycle < now) {
        // The thread was held up (a busy machine): start afresh rather than run a burst.
        next_tick = now + cycle;
        const std::lock_guard lock(mutex_);
        ++stats_.overruns;
      }
    }
    // Send what is due.
    now = Clock::now();
    while (!io_->pending.empty() && io_->pending.front().due <= now) {
      const Pending& p = io_->pending.front();
      (void)io_->socket.send_to(std::span<const std::uint8_t>(p.bytes.data(), p.size), p.to);
      io_->pending.pop_front();
    }
    Clock::time_point wake = next_tick;
    if (!io_->pending.empty()) wake = std::min(wake, io_->pending.front().due);
    if (io_->socket.wait_readable(wake - Clock::now())) {
      while (auto d = io_->socket.receive()) {
        // The kernel's stamp moved onto the steady clock (both clocks tick at one rate).
        double late_s = 0;
        if (d->kernel_time) {
          late_s = std::max(
              0.0, std::chrono::duration<double>(std::chrono::system_clock::now() - *d->kernel_time)
                       .count());
        }
        take(d->bytes, d->from,
             std::chrono::duration<double>(Clock::now() - start).count() - late_s);
      }
    }
  }
}

double peak_speed(const std::vector<MelfaSimMove>& moves, double window_s) {
  double peak = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < moves.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < moves.size() && moves[j].time_s - moves[i].time_s < window_s) ++j;
    if (j >= moves.size()) break;
    const double dt = moves[j].time_s - moves[i].time_s;
    peak = std::max(peak, (moves[j].p_target - moves[i].p_target).norm() / dt);
  }
  return peak;
}

void write_melfa_path_csv(const std::vector<MelfaSimSample>& path,
                          const std::filesystem::path& csv) {
  std::ofstream out(csv);
  if (!out) throw Failure(fmt::format("{}: cannot write this file", csv.string()));
  out << "time_s,state,target_x_mm,target_y_mm,target_z_mm,x_mm,y_mm,z_mm,a_rad,b_rad,c_rad,"
         "q1,q2,q3,q4,q5,q6\n";
  for (const MelfaSimSample& s : path) {
    out << fmt::format("{:.6f},{},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f},{:.6f},{:.6f},{:.6f}",
                       s.time_s, to_string(s.state), 1000 * s.p_target.x(), 1000 * s.p_target.y(),
                       1000 * s.p_target.z(), 1000 * s.p_tool.x(), 1000 * s.p_tool.y(),
                       1000 * s.p_tool.z(), s.abc_tool.x(), s.abc_tool.y(), s.abc_tool.z());
    for (Eigen::Index i = 0; i < 6; ++i) out << fmt::format(",{:.6f}", s.q[i]);
    out << '\n';
  }
  if (!out) throw Failure(fmt::format("{}: cannot write this file", csv.string()));
}

void write_melfa_moves_csv(const std::vector<MelfaSimMove>& moves,
                           const std::filesystem::path& csv) {
  std::ofstream out(csv);
  if (!out) throw Failure(fmt::format("{}: cannot write this file", csv.string()));
  out << "time_s,x_mm,y_mm,z_mm\n";
  for (const MelfaSimMove& m : moves) {
    out << fmt::format("{:.6f},{:.5f},{:.5f},{:.5f}\n", m.time_s, 1000 * m.p_target.x(),
                       1000 * m.p_target.y(), 1000 * m.p_target.z());
  }
  if (!out) throw Failure(fmt::format("{}: cannot write this file", csv.string()));
}

}  // namespace markerservo
