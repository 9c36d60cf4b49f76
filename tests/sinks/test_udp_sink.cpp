#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <bit>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "markerservo/core/error.hpp"
#include "markerservo/sinks/udp_sink.hpp"

namespace markerservo {
namespace {

/// A UDP socket bound to a free loopback port.
class Receiver {
 public:
  Receiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~Receiver() { close(); }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  [[nodiscard]] int port() const { return port_; }
  /// The next datagram, or an empty one after 5 s.
  std::vector<std::uint8_t> next() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return {};
    std::vector<std::uint8_t> d(65536);
    const ssize_t n = ::recv(fd_, d.data(), d.size(), 0);
    d.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return d;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

TwistCommand random_command(std::mt19937& rng, std::uint64_t seq) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TwistCommand c;
  c.sequence = seq;
  c.time_s = 0.01 * static_cast<double>(seq) + u(rng) * 1e-3;
  c.valid = rng() % 4 != 0;
  for (int i = 0; i < 6; ++i) c.twist[i] = c.valid ? u(rng) * 0.5 : 0.0;
  return c;
}

void expect_same(const TwistCommand& a, const TwistCommand& b) {
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.valid, b.valid);
  EXPECT_EQ(a.twist, b.twist);
}

class UdpFormats : public ::testing::TestWithParam<UdpFormat> {};

TEST_P(UdpFormats, ReceiverGetsEveryDatagramInOrderWithExactValues) {
  Receiver receiver;
  UdpSink sink(UdpSinkSettings{"127.0.0.1", receiver.port(), GetParam()});
  EXPECT_EQ(sink.name(), "udp:127.0.0.1:" + std::to_string(receiver.port()));
  std::mt19937 rng{42};
  std::vector<TwistCommand> sent;
  // Bursts of 20 before reading: in order, none lost, without overrunning the receive buffer.
  for (std::uint64_t burst = 0; burst < 10; ++burst) {
    for (std::uint64_t i = 0; i < 20; ++i) {
      sent.push_back(random_command(rng, burst * 20 + i));
      sink.send(sent.back());
    }
    for (std::size_t i = sent.size() - 20; i < sent.size(); ++i) {
      const auto d = receiver.next();
      if (GetParam() == UdpFormat::binary) {
        EXPECT_EQ(d.size(), kTwistBinarySize);
      }
      const auto got = decode_twist(d);
      ASSERT_TRUE(got.has_value()) << i;
      expect_same(*got, sent[i]);
    }
  }
  EXPECT_EQ(sink.sent(), 200u);
  EXPECT_EQ(sink.dropped(), 0u);
  // stop(): a last invalid zero command, one past the last sequence number.
  sink.stop();
  const auto last = decode_twist(receiver.next());
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->sequence, 200u);
  EXPECT_FALSE(last->valid);
  EXPECT_EQ(last->twist, Vector6d::Zero());
  sink.stop();
  sink.send(sent[0]);
  EXPECT_EQ(sink.sent(), 201u);
}

INSTANTIATE_TEST_SUITE_P(Both, UdpFormats, ::testing::Values(UdpFormat::json, UdpFormat::binary));

TEST(UdpSink, NoReceiverIsNotAnError) {
  Receiver gone;
  const int port = gone.port();
  gone.close();  // nothing listens there now: every datagram draws "port unreachable"
  UdpSink sink(UdpSinkSettings{"127.0.0.1", port, UdpFormat::json});
  TwistCommand c;
  c.valid = true;
  for (std::uint64_t i = 0; i < 50; ++i) {
    c.sequence = i;
    EXPECT_NO_THROW(sink.send(c));
  }
  EXPECT_EQ(sink.sent(), 50u);
  EXPECT_EQ(sink.dropped(), 0u);
}

TEST(UdpSink, HostNamesResolve) {
  // A machine whose resolver does not know "localhost" (a bare chroot, say) cannot show
  // name resolution; the sink's error for that case is checked below.
  addrinfo hints{};
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* found = nullptr;
  if (::getaddrinfo("localhost", "9", &hints, &found) != 0) {
    GTEST_SKIP() << "this machine's resolver does not resolve localhost";
  }
  ::freeaddrinfo(found);
  Receiver receiver;
  UdpSink sink(UdpSinkSettings{"localhost", receiver.port(), UdpFormat::binary});
  TwistCommand c;
  c.sequence = 7;
  sink.send(c);
  // localhost may resolve to ::1 first; then this receiver on 127.0.0.1 hears nothing, so
  // only the resolution and the send are checked here.
  EXPECT_EQ(sink.sent() + sink.dropped(), 1u);
}

TEST(UdpSink, AnUnknownHostIsAnErrorNamingIt) {
  try {
    UdpSink sink(UdpSinkSettings{"no-such-host.invalid", 9, UdpFormat::json});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind("sinks.udp.host = no-such-host.invalid: cannot resolve", 0), 0u)
        << e.what();
  }
}

TEST(UdpDatagram, BinaryLayoutIsLittleEndianWithMagicVersionAndSize) {
  TwistCommand c;
  c.sequence = 0x0102030405060708ull;
  c.time_s = 1.5;
  c.valid = true;
  c.twist << 0.25, -0.5, 1, 2, -3, 4;
  const auto b = encode_twist_binary(c);
  ASSERT_EQ(b.size(), 80u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "MSTW");
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(b[6], 80);
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(b[8], 0x08);
  EXPECT_EQ(b[15], 0x01);
  auto f64 = [&](std::size_t at) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
    return std::bit_cast<double>(v);
  };
  EXPECT_EQ(f64(16), 1.5);
  EXPECT_EQ(b[24], 1);
  EXPECT_EQ(b[25] | b[26] | b[27] | b[28] | b[29] | b[30] | b[31], 0);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(f64(32 + 8 * static_cast<std::size_t>(i)), c.twist[i]);
}

TEST(UdpDatagram, JsonHasTheDocumentedFields) {
  TwistCommand c;
  c.sequence = 12;
  c.time_s = 0.4;
  c.valid = true;
  c.twist << 0.1, 0.2, 0.3, -0.1, -0.2, -0.3;
  const auto j = nlohmann::json::parse(encode_twist_json(c));
  EXPECT_EQ(j.size(), 6u);
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["seq"], 12);
  EXPECT_EQ(j["time"], 0.4);
  EXPECT_EQ(j["valid"], true);
  EXPECT_EQ(j["linear"], nlohmann::json({0.1, 0.2, 0.3}));
  EXPECT_EQ(j["angular"], nlohmann::json({-0.1, -0.2, -0.3}));
}

TEST(UdpDatagram, DecodeRejectsWhatIsNotADatagram) {
  TwistCommand c;
  c.valid = true;
  auto b = encode_twist_binary(c);
  ASSERT_TRUE(decode_twist(b).has_value());
  auto bad = b;
  bad[4] = 2;  // version 2
  EXPECT_FALSE(decode_twist(bad).has_value());
  bad = b;
  bad.pop_back();
  EXPECT_FALSE(decode_twist(bad).has_value());
  bad = b;
  bad[6] = 81;
  EXPECT_FALSE(decode_twist(bad).has_value());
  auto text = [](const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  EXPECT_TRUE(decode_twist(text(encode_twist_json(c))).has_value());
  EXPECT_FALSE(decode_twist(text("{\"version\": 1")).has_value());
  EXPECT_FALSE(decode_twist(text("[1, 2]")).has_value());
  EXPECT_FALSE(
      decode_twist(
          text(R"({"version":1,"seq":1,"time":0,"valid":true,"linear":[0,0],"angular":[0,0,0]})"))
          .has_value());
  EXPECT_FALSE(
      decode_twist(
          text(R"({"version":2,"seq":1,"time":0,"valid":true,"linear":[0,0,0],"angular":[0,0,0]})"))
          .has_value());
  EXPECT_FALSE(
      decode_twist(
          text(
              R"({"version":1,"seq":-1,"time":0,"valid":true,"linear":[0,0,0],"angular":[0,0,0]})"))
          .has_value());
  EXPECT_FALSE(decode_twist({}).has_value());
}

// NaN or infinity in a datagram marked valid would reach a robot driver as a speed: both
// forms refuse a non-finite time or twist component, valid or not.
TEST(UdpDatagram, DecodeRejectsNonFiniteTimesAndTwists) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  TwistCommand good;
  good.sequence = 7;
  good.time_s = 0.25;
  good.valid = true;
  good.twist << 0.1, 0, 0, 0, 0, 0.2;
  ASSERT_TRUE(decode_twist(encode_twist_binary(good)).has_value());
  for (const bool valid : {true, false}) {
    for (int field = -1; field < 6; ++field) {
      for (const double bad : {nan, inf, -inf}) {
        TwistCommand c = good;
        c.valid = valid;
        (field < 0 ? c.time_s : c.twist[field]) = bad;
        EXPECT_FALSE(decode_twist(encode_twist_binary(c)).has_value())
            << "binary, valid " << valid << ", field " << field << " = " << bad;
      }
    }
  }
  // JSON has no NaN or infinity literal, and numbers beyond the double range are refused
  // (by the parser today; by the finite check should a parser turn them into infinity).
  auto text = [](const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  ASSERT_TRUE(decode_twist(text(R"({"version":1,"seq":1,"time":0,"valid":true,)"
                                R"("linear":[1e300,0,0],"angular":[0,0,0]})"))
                  .has_value());
  for (const char* json :
       {R"({"version":1,"seq":1,"time":0,"valid":true,"linear":[1e999,0,0],"angular":[0,0,0]})",
        R"({"version":1,"seq":1,"time":0,"valid":true,"linear":[0,0,0],"angular":[0,-1e999,0]})",
        R"({"version":1,"seq":1,"time":1e999,"valid":true,"linear":[0,0,0],"angular":[0,0,0]})",
        R"({"version":1,"seq":1,"time":0,"valid":false,"linear":[0,0,0],"angular":[0,0,1e999]})",
        R"({"version":1,"seq":1,"time":0,"valid":true,"linear":[NaN,0,0],"angular":[0,0,0]})"}) {
    EXPECT_FALSE(decode_twist(text(json)).has_value()) << json;
  }
}

}  // namespace
}  // namespace markerservo
