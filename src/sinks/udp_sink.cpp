#include "markerservo/sinks/udp_sink.hpp"

#include <fmt/format.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "markerservo/core/error.hpp"

namespace markerservo {
namespace {

void put_le(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v, std::size_t bytes) {
  for (std::size_t i = 0; i < bytes; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

std::uint64_t get_le(std::span<const std::uint8_t> in, std::size_t at, std::size_t bytes) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(in[at + i]) << (8 * i);
  return v;
}

/// A receiver that moves a robot must not be handed NaN or infinity, whatever `valid` says.
/// The binary form carries any bit pattern. nlohmann's parser already refuses NaN, Infinity
/// and numbers beyond the double range (1e999) in JSON; the check holds whatever it accepts.
bool finite(const TwistCommand& c) { return std::isfinite(c.time_s) && c.twist.allFinite(); }

std::optional<TwistCommand> decode_binary(std::span<const std::uint8_t> d) {
  if (d.size() != kTwistBinarySize ||
      !std::equal(kTwistMagic.begin(), kTwistMagic.end(), d.begin()) ||
      get_le(d, 4, 2) != kTwistVersion || get_le(d, 6, 2) != kTwistBinarySize) {
    return std::nullopt;
  }
  TwistCommand c;
  c.sequence = get_le(d, 8, 8);
  c.time_s = std::bit_cast<double>(get_le(d, 16, 8));
  c.valid = (get_le(d, 24, 4) & 1u) != 0;
  for (int i = 0; i < 6; ++i) {
    c.twist[i] = std::bit_cast<double>(get_le(d, 32 + 8 * static_cast<std::size_t>(i), 8));
  }
  return finite(c) ? std::optional(c) : std::nullopt;
}

std::optional<TwistCommand> decode_json(std::span<const std::uint8_t> d) {
  const nlohmann::json j = nlohmann::json::parse(d.begin(), d.end(), nullptr, false);
  if (!j.is_object()) return std::nullopt;
  auto number = [&](const char* k) { return j.contains(k) && j[k].is_number(); };
  auto triple = [&](const char* k) {
    if (!j.contains(k) || !j[k].is_array() || j[k].size() != 3) return false;
    return std::all_of(j[k].begin(), j[k].end(), [](const auto& v) { return v.is_number(); });
  };
  if (!number("version") || j["version"] != kTwistVersion || !j.contains("seq") ||
      !j["seq"].is_number_unsigned() || !number("time") || !j.contains("valid") ||
      !j["valid"].is_boolean() || !triple("linear") || !triple("angular")) {
    return std::nullopt;
  }
  TwistCommand c;
  c.sequence = j["seq"].get<std::uint64_t>();
  c.time_s = j["time"].get<double>();
  c.valid = j["valid"].get<bool>();
  for (std::size_t i = 0; i < 3; ++i) {
    c.twist[static_cast<int>(i)] = j["linear"][i].get<double>();
    c.twist[static_cast<int>(i) + 3] = j["angular"][i].get<double>();
  }
  return finite(c) ? std::optional(c) : std::nullopt;
}

}  // namespace

std::string encode_twist_json(const TwistCommand& c) {
  const nlohmann::json j = {
      {"version", kTwistVersion},
      {"seq", c.sequence},
      {"time", c.time_s},
      {"valid", c.valid},
      {"linear", {c.twist[0], c.twist[1], c.twist[2]}},
      {"angular", {c.twist[3], c.twist[4], c.twist[5]}},
  };
  return j.dump();
}

std::vector<std::uint8_t> encode_twist_binary(const TwistCommand& c) {
  std::vector<std::uint8_t> out(kTwistBinarySize, 0);
  std::copy(kTwistMagic.begin(), kTwistMagic.end(), out.begin());
  put_le(out, 4, kTwistVersion, 2);
  put_le(out, 6, kTwistBinarySize, 2);
  put_le(out, 8, c.sequence, 8);
  put_le(out, 16, std::bit_cast<std::uint64_t>(c.time_s), 8);
  put_le(out, 24, c.valid ? 1u : 0u, 4);
  for (int i = 0; i < 6; ++i) {
    put_le(out, 32 + 8 * static_cast<std::size_t>(i), std::bit_cast<std::uint64_t>(c.twist[i]), 8);
  }
  return out;
}

std::optional<TwistCommand> decode_twist(std::span<const std::uint8_t> datagram) {
  if (datagram.size() >= 4 &&
      std::equal(kTwistMagic.begin(), kTwistMagic.end(), datagram.begin())) {
    return decode_binary(datagram);
  }
  return decode_json(datagram);
}

UdpSink::UdpSink(const UdpSinkSettings& config) {
  binary_ = config.format == UdpFormat::binary;
  const std::string key = fmt::format("sinks.udp.host = {}", config.host);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(config.port);
  if (const int rc = ::getaddrinfo(config.host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    throw Failure(fmt::format("{}: cannot resolve: {}", key, ::gai_strerror(rc)));
  }
  fd_ = ::socket(found->ai_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  // connect() fixes the destination; ICMP "port unreachable" then shows as ECONNREFUSED on a
  // later send, which send() ignores.
  const bool ok = fd_ >= 0 && ::connect(fd_, found->ai_addr, found->ai_addrlen) == 0;
  const std::string why = std::strerror(errno);
  ::freeaddrinfo(found);
  if (!ok) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw Failure(fmt::format("{}: cannot open a UDP socket to it: {}", key, why));
  }
  name_ = fmt::format("udp:{}:{}", config.host, config.port);
}

UdpSink::~UdpSink() { stop(); }

std::string UdpSink::name() const { return name_; }

void UdpSink::send(const TwistCommand& command) {
  if (fd_ < 0) return;
  std::vector<std::uint8_t> bytes;
  if (binary_) {
    bytes = encode_twist_binary(command);
  } else {
    const std::string text = encode_twist_json(command);
    bytes.assign(text.begin(), text.end());
  }
  last_sequence_ = command.sequence;
  last_time_ = command.time_s;
  // A pending ECONNREFUSED (an earlier datagram found no receiver) fails this send once
  // without sending it; the retry sends it.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(bytes.size())) {
      ++sent_;
      return;
    }
    if (n < 0 && (errno == ECONNREFUSED || errno == EINTR)) continue;
    break;
  }
  ++dropped_;
}

void UdpSink::stop() {
  if (fd_ < 0) return;
  TwistCommand last;
  last.sequence = sent_ + dropped_ > 0 ? last_sequence_ + 1 : 0;
  last.time_s = last_time_;
  send(last);
  ::close(fd_);
  fd_ = -1;
}

}  // namespace markerservo
