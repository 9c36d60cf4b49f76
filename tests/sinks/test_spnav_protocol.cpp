#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <random>

#include "markerservo/sinks/spnav_protocol.hpp"

namespace markerservo::spnav {
namespace {

using Messages = std::vector<std::vector<std::uint8_t>>;
using Words = std::array<std::int32_t, 8>;

std::vector<std::uint8_t> bytes_of(std::int32_t w) {
  std::vector<std::uint8_t> b(4);
  std::memcpy(b.data(), &w, 4);
  return b;
}

std::vector<std::uint8_t> request(std::int32_t req, Words w = {}) {
  w[0] = kRequestTag | req;
  std::vector<std::uint8_t> b(32);
  std::memcpy(b.data(), w.data(), 32);
  return b;
}

Words words_of(const std::vector<std::uint8_t>& m) {
  EXPECT_EQ(m.size(), 32u);
  Words w{};
  std::memcpy(w.data(), m.data(), std::min<std::size_t>(m.size(), 32));
  return w;
}

std::int32_t word_of(const std::vector<std::uint8_t>& m) {
  EXPECT_EQ(m.size(), 4u);
  std::int32_t w = 0;
  std::memcpy(&w, m.data(), std::min<std::size_t>(m.size(), 4));
  return w;
}

/// A session after a protocol-1 handshake, its echo checked.
Session v1_session() {
  Session s;
  Messages out;
  EXPECT_TRUE(s.feed(bytes_of(0x7faa5501), out));
  EXPECT_EQ(out.size(), 1u);
  EXPECT_EQ(word_of(out.at(0)), 0x7faa5501);
  return s;
}

/// One request's single response.
Words ask(Session& s, std::int32_t req, Words w = {}) {
  Messages out;
  EXPECT_TRUE(s.feed(request(req, w), out));
  EXPECT_EQ(out.size(), 1u);
  const Words r = out.empty() ? Words{} : words_of(out[0]);
  EXPECT_EQ(r[0], kRequestTag | req);
  return r;
}

TEST(SpnavProtocol, HandshakeVersion1SwitchesToProtocol1WithItsDefaultMask) {
  Session s;
  EXPECT_EQ(s.state(), Session::State::handshake);
  EXPECT_FALSE(s.ready());
  s = v1_session();
  EXPECT_EQ(s.state(), Session::State::protocol1);
  EXPECT_TRUE(s.ready());
  EXPECT_EQ(s.event_mask(), kMaskMotion | kMaskButton | kMaskDevice);
}

TEST(SpnavProtocol, HandshakeForALaterVersionIsAnsweredWithVersion1) {
  Session s;
  Messages out;
  EXPECT_TRUE(s.feed(bytes_of(0x7faa5507), out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(word_of(out[0]), 0x7faa5501);
  EXPECT_EQ(s.state(), Session::State::protocol1);
}

TEST(SpnavProtocol, HandshakeForVersion0StaysOnProtocol0) {
  Session s;
  Messages out;
  EXPECT_TRUE(s.feed(bytes_of(0x7faa5500), out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(word_of(out[0]), 0x7faa5500);
  EXPECT_EQ(s.state(), Session::State::protocol0);
  EXPECT_EQ(s.event_mask(), kMaskMotion | kMaskButton);
}

TEST(SpnavProtocol, Protocol0WordsAreSensitivitiesAndBadOnesAreIgnored) {
  Session s;
  Messages out;
  EXPECT_TRUE(s.feed(bytes_of(std::bit_cast<std::int32_t>(2.0f)), out));
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.state(), Session::State::protocol0);
  EXPECT_FLOAT_EQ(s.sensitivity(), 2.0f);
  for (float bad : {0.0f, -1.0f, 1e9f, std::numeric_limits<float>::quiet_NaN()}) {
    EXPECT_TRUE(s.feed(bytes_of(std::bit_cast<std::int32_t>(bad)), out));
    EXPECT_FLOAT_EQ(s.sensitivity(), 2.0f) << bad;
  }
  // A protocol-0 client may still ask for protocol 1 later.
  EXPECT_TRUE(s.feed(bytes_of(0x7faa5501), out));
  EXPECT_EQ(s.state(), Session::State::protocol1);
}

TEST(SpnavProtocol, NoHandshakeInTimeMeansProtocol0) {
  Session s;
  s.handshake_timed_out();
  EXPECT_EQ(s.state(), Session::State::protocol0);
  EXPECT_TRUE(s.ready());
  s = v1_session();
  s.handshake_timed_out();  // too late to matter
  EXPECT_EQ(s.state(), Session::State::protocol1);
}

TEST(SpnavProtocol, DeviceQueriesAreAnsweredAsASixAxisTwoButtonSpaceNavigator) {
  Session s = v1_session();
  Words r = ask(s, kDevNaxes);
  EXPECT_EQ(r[1], 6);
  EXPECT_EQ(r[7], 0);
  r = ask(s, kDevNbuttons);
  EXPECT_EQ(r[1], 2);
  EXPECT_EQ(r[7], 0);
  r = ask(s, kDevType);
  EXPECT_EQ(r[1], 0x206);
  EXPECT_EQ(r[7], 0);
  EXPECT_EQ(ask(s, kDevUsbid)[7], -1);
  EXPECT_EQ(ask(s, kDevPath)[7], -1);
}

TEST(SpnavProtocol, DeviceNameComesIn24ByteChunksWithTheRemainingLength) {
  Session s = v1_session();
  Messages out;
  EXPECT_TRUE(s.feed(request(kDevName), out));
  const std::string name = kDeviceName;
  ASSERT_EQ(out.size(), (name.size() + 23) / 24);
  std::string got;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Words r = words_of(out[i]);
    EXPECT_EQ(r[0], kRequestTag | kDevName);
    const std::int32_t remaining = static_cast<std::int32_t>(name.size() - 24 * i);
    EXPECT_EQ(r[7], remaining | (i > 0 ? kStringContinued : 0));
    got.append(reinterpret_cast<const char*>(&r[1]), std::min(24, remaining));
  }
  EXPECT_EQ(got, name);
}

TEST(SpnavProtocol, SensitivityAndEventMaskAreSetAndRead) {
  Session s = v1_session();
  EXPECT_EQ(ask(s, kSetSens, {0, std::bit_cast<std::int32_t>(0.5f)})[7], 0);
  EXPECT_FLOAT_EQ(s.sensitivity(), 0.5f);
  EXPECT_FLOAT_EQ(std::bit_cast<float>(ask(s, kGetSens)[1]), 0.5f);
  // libspnav 1.0 sends the low half of a double: 0.0f for 1.0. Refused, unchanged.
  EXPECT_EQ(ask(s, kSetSens, {0, 0})[7], -1);
  EXPECT_FLOAT_EQ(s.sensitivity(), 0.5f);
  EXPECT_EQ(ask(s, kSetEvmask, {0, kMaskButton})[7], 0);
  EXPECT_EQ(s.event_mask(), kMaskButton);
  const Words r = ask(s, kGetEvmask);
  EXPECT_EQ(r[1], kMaskButton);
  EXPECT_EQ(r[7], 0);
}

TEST(SpnavProtocol, ConfigurationIsReadOnlyAndUnknownRequestsAreRefused) {
  Session s = v1_session();
  EXPECT_FLOAT_EQ(std::bit_cast<float>(ask(s, kCfgGetSens)[1]), 1.0f);
  const Words map = ask(s, kCfgGetAxismap, {0, 4});
  EXPECT_EQ(map[2], 4);
  EXPECT_EQ(map[7], 0);
  EXPECT_EQ(ask(s, kCfgGetAxismap, {0, 6})[7], -1);
  EXPECT_EQ(ask(s, 0x3000)[7], -1);  // set global sensitivity
  EXPECT_EQ(ask(s, 0x3ffe)[7], -1);  // save the config file
  EXPECT_EQ(ask(s, 0x4000)[7], -1);  // reset the config
  EXPECT_EQ(ask(s, 0x2fff)[7], -1);
  EXPECT_EQ(ask(s, 0x0042)[7], -1);
  EXPECT_EQ(s.state(), Session::State::protocol1);
}

TEST(SpnavProtocol, ClientNameIsReassembledAndNotAnswered) {
  Session s = v1_session();
  const std::string name = "a client with a name longer than one chunk";
  // As libspnav's send_str: data[0..5] the next 24 bytes, data[6] the remaining length.
  Messages out;
  int left = static_cast<int>(name.size());
  for (std::size_t at = 0; at < name.size(); at += 24) {
    Words w{};
    std::memcpy(&w[1], name.data() + at, std::min<std::size_t>(24, name.size() - at));
    w[7] = left | (at > 0 ? kStringContinued : 0);
    left -= 24;
    auto packet = request(kSetName, w);
    packet[2] = packet[3] = 0;  // libspnav sends string uploads without the request tag
    EXPECT_TRUE(s.feed(packet, out));
  }
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(s.name(), name);
}

TEST(SpnavProtocol, ARequestWithAnotherTagBreaksTheProtocol) {
  Session s = v1_session();
  Messages out;
  std::vector<std::uint8_t> junk(32, 0x41);
  EXPECT_FALSE(s.feed(junk, out));
  EXPECT_EQ(s.state(), Session::State::violated);
  EXPECT_FALSE(s.ready());
  EXPECT_FALSE(s.feed(request(kDevNaxes), out));
  EXPECT_TRUE(out.empty());
}

TEST(SpnavProtocol, AnySplitOfTheStreamGivesTheSameAnswers) {
  std::vector<std::uint8_t> stream = bytes_of(0x7faa5501);
  for (const std::int32_t req : {kDevName, kDevNaxes, kGetEvmask, kSetSens, kGetSens, kDevType}) {
    const auto r = request(req, {0, std::bit_cast<std::int32_t>(3.0f)});
    stream.insert(stream.end(), r.begin(), r.end());
  }
  Session whole;
  Messages expected;
  ASSERT_TRUE(whole.feed(stream, expected));
  std::mt19937 rng{42};
  for (int trial = 0; trial < 200; ++trial) {
    Session s;
    Messages out;
    for (std::size_t at = 0; at < stream.size();) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 40, stream.size() - at);
      ASSERT_TRUE(s.feed({stream.data() + at, n}, out));
      at += n;
    }
    EXPECT_EQ(out, expected);
    EXPECT_FLOAT_EQ(s.sensitivity(), 3.0f);
  }
}

TEST(SpnavProtocol, EventsAreEightHostOrderInts) {
  const Words m = words_of(encode_motion({1, -2, 3, -4, 5, -6}, 16));
  EXPECT_EQ(m, (Words{0, 1, -2, 3, -4, 5, -6, 16}));
  const Words p = words_of(encode_button(1, true));
  EXPECT_EQ(p[0], 1);
  EXPECT_EQ(p[1], 1);
  const Words r = words_of(encode_button(0, false));
  EXPECT_EQ(r[0], 2);
  EXPECT_EQ(r[1], 0);
}

TEST(SpnavProtocol, MotionCountsFollowTheSpaceMouseAxesAndSigns) {
  // Robot REP-103 (x forward, y left, z up) -> spnav (x right, y up, z away; ROS's inverse).
  auto counts = [](int axis, double value) {
    Vector6d t = Vector6d::Zero();
    t[axis] = value;
    return motion_counts(t, 0.25, 0.5, 350);
  };
  using C = std::array<std::int32_t, 6>;
  EXPECT_EQ(counts(0, 0.25), (C{0, 0, 350, 0, 0, 0}));    // forward: z away
  EXPECT_EQ(counts(1, 0.125), (C{-175, 0, 0, 0, 0, 0}));  // left: -x
  EXPECT_EQ(counts(2, 0.05), (C{0, 70, 0, 0, 0, 0}));     // up: y
  EXPECT_EQ(counts(3, 0.5), (C{0, 0, 0, 0, 0, 350}));     // roll: rz
  EXPECT_EQ(counts(4, 0.25), (C{0, 0, 0, -175, 0, 0}));   // pitch: -rx
  EXPECT_EQ(counts(5, -0.1), (C{0, 0, 0, 0, -70, 0}));    // yaw: ry
  EXPECT_EQ(counts(0, 10.0), (C{0, 0, 350, 0, 0, 0}));    // clamped to full scale
  EXPECT_EQ(counts(0, -std::numeric_limits<double>::infinity()), (C{0, 0, -350, 0, 0, 0}));
  EXPECT_EQ(counts(0, std::numeric_limits<double>::quiet_NaN()), (C{}));
  EXPECT_EQ(counts(0, 0.25 * 100.4 / 350), (C{0, 0, 100, 0, 0, 0}));  // nearest count
  Vector6d t = Vector6d::Zero();
  t[0] = 0.25;
  EXPECT_EQ(motion_counts(t, 0.25, 0.5, 350, 2.0)[2], 700);  // sensitivity after the clamp
  EXPECT_EQ(motion_counts(t, 0.25, 0.5, 512)[2], 512);
}

}  // namespace
}  // namespace markerservo::spnav
