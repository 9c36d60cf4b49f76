#include "markerservo/sinks/spnav_protocol.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

namespace markerservo::spnav {
namespace {

constexpr std::size_t kMaxName = 256;

std::vector<std::uint8_t> to_bytes(const std::array<std::int32_t, 8>& words) {
  std::vector<std::uint8_t> out(kMessageSize);
  std::memcpy(out.data(), words.data(), kMessageSize);
  return out;
}

std::vector<std::uint8_t> word_bytes(std::int32_t word) {
  std::vector<std::uint8_t> out(sizeof word);
  std::memcpy(out.data(), &word, sizeof word);
  return out;
}

bool is_handshake(std::int32_t word) {
  return (static_cast<std::uint32_t>(word) & 0xffffff00u) ==
         static_cast<std::uint32_t>(kRequestTag | kChangeProtocol);
}

/// The answer to request `q` with status `status` (data[6]); the type is echoed.
std::vector<std::uint8_t> response(std::array<std::int32_t, 8> q, std::int32_t status) {
  q[7] = status;  // q[0] is the type, so data[6] is q[7]
  return to_bytes(q);
}

}  // namespace

bool Session::feed(std::span<const std::uint8_t> bytes,
                   std::vector<std::vector<std::uint8_t>>& out) {
  for (const std::uint8_t b : bytes) {
    if (state_ == State::violated) return false;
    pending_.push_back(b);
    if (state_ != State::protocol1) {
      if (pending_.size() < sizeof(std::int32_t)) continue;
      std::int32_t word = 0;
      std::memcpy(&word, pending_.data(), sizeof word);
      pending_.clear();
      handle_word(word, out);
    } else {
      if (pending_.size() < kMessageSize) continue;
      std::array<std::int32_t, 8> q{};
      std::memcpy(q.data(), pending_.data(), kMessageSize);
      pending_.clear();
      if (!handle_request(q, out)) state_ = State::violated;
    }
  }
  return state_ != State::violated;
}

void Session::handshake_timed_out() {
  if (state_ == State::handshake) state_ = State::protocol0;
}

void Session::handle_word(std::int32_t word, std::vector<std::vector<std::uint8_t>>& out) {
  // Before and in protocol 0 a word is a protocol change request or a float sensitivity.
  if (is_handshake(word)) {
    const int wanted = word & 0xff;
    const int chosen = std::min(wanted, kMaxProtocol);
    out.push_back(word_bytes(kRequestTag | kChangeProtocol | chosen));
    if (chosen >= 1) {
      state_ = State::protocol1;
      evmask_ = kMaskMotion | kMaskButton | kMaskDevice;
    } else {
      state_ = State::protocol0;
    }
    return;
  }
  state_ = State::protocol0;
  set_sensitivity(std::bit_cast<float>(word));
}

void Session::set_sensitivity(float s) {
  if (std::isfinite(s) && s >= kMinSensitivity && s <= kMaxSensitivity) sensitivity_ = s;
}

bool Session::handle_request(const std::array<std::int32_t, 8>& q,
                             std::vector<std::vector<std::uint8_t>>& out) {
  // libspnav tags requests, except the string uploads (SET_NAME, SCFG_SERDEV), which its
  // send_str sends untagged; spacenavd looks at the low half only. Any other high half is
  // not libspnav talking.
  const auto high = static_cast<std::uint32_t>(q[0]) & 0xffff0000u;
  if (high != static_cast<std::uint32_t>(kRequestTag) && high != 0) return false;
  const std::int32_t request = q[0] & 0xffff;
  std::array<std::int32_t, 8> r = q;
  auto answer = [&](std::int32_t status) { out.push_back(response(r, status)); };
  auto index_ok = [&](int count) { return q[1] >= 0 && q[1] < count; };
  switch (request) {
    case kSetName:
    case kCfgSetSerdev: {
      // String uploads get no response (libspnav does not wait for one).
      if (request == kCfgSetSerdev) return true;
      const std::int32_t remaining = q[7] & 0xffff;
      const bool first = (q[7] & kStringContinued) == 0;
      if (first) {
        name_in_.clear();
      } else if (remaining != name_left_) {
        name_left_ = -1;  // out of sequence: forget the partial name
        return true;
      }
      const std::size_t take =
          std::min<std::size_t>(static_cast<std::size_t>(remaining), kStringChunk);
      const char* text = reinterpret_cast<const char*>(&q[1]);
      name_in_.append(text, std::find(text, text + take, '\0'));
      name_left_ = remaining - static_cast<std::int32_t>(take);
      if (name_left_ <= 0) {
        name_ = name_in_.substr(0, kMaxName);
        name_in_.clear();
        name_left_ = -1;
      } else if (name_in_.size() > kMaxName) {
        name_in_.resize(kMaxName);
      }
      return true;
    }
    case kSetSens: {
      const float s = std::bit_cast<float>(q[1]);
      const bool ok = std::isfinite(s) && s >= kMinSensitivity && s <= kMaxSensitivity;
      if (ok) sensitivity_ = s;
      answer(ok ? 0 : -1);
      return true;
    }
    case kGetSens:
      r[1] = std::bit_cast<std::int32_t>(sensitivity_);
      answer(0);
      return true;
    case kSetEvmask:
      evmask_ = static_cast<std::uint32_t>(q[1]);
      answer(0);
      return true;
    case kGetEvmask:
      r[1] = static_cast<std::int32_t>(evmask_);
      answer(0);
      return true;
    case kDevName:
      for (auto& packet : encode_string(q[0], kDeviceName)) out.push_back(std::move(packet));
      return true;
    case kDevNaxes:
      r[1] = kAxes;
      answer(0);
      return true;
    case kDevNbuttons:
      r[1] = kButtons;
      answer(0);
      return true;
    case kDevType:
      r[1] = kDeviceType;
      answer(0);
      return true;
    case kCfgGetSerdev:
      for (auto& packet : encode_string(q[0], "")) out.push_back(std::move(packet));
      return true;
    // The daemon's configuration is markerservo's config file: fixed neutral answers.
    case kCfgGetSens:
      r[1] = std::bit_cast<std::int32_t>(1.0f);
      answer(0);
      return true;
    case kCfgGetSensAxis:
      for (int i = 1; i <= 6; ++i) r[i] = std::bit_cast<std::int32_t>(1.0f);
      answer(0);
      return true;
    case kCfgGetDeadzone:
      r[2] = 0;
      answer(index_ok(kAxes) ? 0 : -1);
      return true;
    case kCfgGetInvert:
      for (int i = 1; i <= 6; ++i) r[i] = 0;
      answer(0);
      return true;
    case kCfgGetAxismap:
      r[2] = q[1];
      answer(index_ok(kAxes) ? 0 : -1);
      return true;
    case kCfgGetBnmap:
      r[2] = q[1];
      answer(index_ok(kButtons) ? 0 : -1);
      return true;
    case kCfgGetBnaction:
    case kCfgGetKbmap:
      r[2] = 0;
      answer(index_ok(kButtons) ? 0 : -1);
      return true;
    case kCfgGetSwapyz:
    case kCfgGetLed:
    case kCfgGetGrab:
      r[1] = 0;
      answer(0);
      return true;
    case kCfgGetRepeat:
      r[1] = -1;  // no auto-repeat
      answer(0);
      return true;
    default:
      // DEV_PATH and DEV_USBID (no device file, not a USB device), every configuration
      // change, and requests this server does not know: refused, but answered.
      answer(-1);
      return true;
  }
}

std::vector<std::uint8_t> encode_motion(const std::array<std::int32_t, 6>& counts,
                                        std::int32_t period_ms) {
  std::array<std::int32_t, 8> e{kMotion};
  std::copy(counts.begin(), counts.end(), e.begin() + 1);
  e[7] = period_ms;
  return to_bytes(e);
}

std::vector<std::uint8_t> encode_button(int button, bool pressed) {
  std::array<std::int32_t, 8> e{pressed ? kPress : kRelease, button, pressed ? 1 : 0};
  return to_bytes(e);
}

std::vector<std::vector<std::uint8_t>> encode_string(std::int32_t type, const std::string& text) {
  std::vector<std::vector<std::uint8_t>> out;
  const std::size_t length = std::min<std::size_t>(text.size(), 0xffff);
  std::size_t at = 0;
  do {
    std::array<std::int32_t, 8> r{type};
    const std::size_t take = std::min(kStringChunk, length - at);
    std::memcpy(&r[1], text.data() + at, take);
    r[7] = static_cast<std::int32_t>(length - at) | (at > 0 ? kStringContinued : 0);
    out.push_back(to_bytes(r));
    at += take;
  } while (at < length);
  return out;
}

std::array<std::int32_t, 6> motion_counts(const Vector6d& twist_robot, double linear_speed,
                                          double angular_speed, int full_scale,
                                          double sensitivity) {
  // spnav axis i <- sign * robot axis
  static constexpr std::array<int, 6> kFrom{1, 2, 0, 4, 5, 3};
  static constexpr std::array<double, 6> kSign{-1, 1, 1, -1, 1, 1};
  std::array<std::int32_t, 6> counts{};
  for (std::size_t i = 0; i < 6; ++i) {
    const double speed = i < 3 ? linear_speed : angular_speed;
    double v = kSign[i] * twist_robot[kFrom[i]] / speed * full_scale;
    if (std::isnan(v)) v = 0;
    v = std::clamp(v, -static_cast<double>(full_scale), static_cast<double>(full_scale));
    counts[i] = static_cast<std::int32_t>(std::lround(v * sensitivity));
  }
  return counts;
}

}  // namespace markerservo::spnav
