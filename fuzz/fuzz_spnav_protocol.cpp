// libFuzzer target: arbitrary bytes as what a space-mouse client sends, split into reads of
// arbitrary sizes, into the spacenavd protocol parser. Every answer must be a well-formed
// message, the client's settings must stay in range, and a broken protocol must stick.
// Build and run with scripts/fuzz.sh SECONDS fuzz_spnav_protocol.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "markerservo/sinks/spnav_protocol.hpp"

namespace spnav = markerservo::spnav;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  // The first byte seeds the read sizes (1..64 bytes) and when the handshake times out.
  std::uint32_t state = data[0] * 2654435761u + 1;
  auto next = [&] {
    state = state * 1103515245u + 12345u;
    return state >> 16;
  };
  spnav::Session session;
  std::vector<std::vector<std::uint8_t>> out;
  bool broken = false;
  for (std::size_t at = 1; at < size;) {
    const std::size_t n = std::min<std::size_t>(1 + next() % 64, size - at);
    if (next() % 8 == 0) session.handshake_timed_out();
    const bool ok = session.feed({data + at, n}, out);
    if (broken && ok) __builtin_trap();  // a violation must stick
    broken = !ok;
    if (!ok && session.state() != spnav::Session::State::violated) __builtin_trap();
    at += n;
  }
  for (const auto& m : out) {
    if (m.size() == 4) {
      std::int32_t w = 0;
      std::memcpy(&w, m.data(), 4);
      if ((w & ~0xff) != (spnav::kRequestTag | spnav::kChangeProtocol) || (w & 0xff) > 1) {
        __builtin_trap();
      }
    } else if (m.size() == spnav::kMessageSize) {
      std::int32_t type = 0;
      std::memcpy(&type, m.data(), 4);
      if ((type & 0xffff0000) != spnav::kRequestTag && (type & 0xffff0000) != 0) __builtin_trap();
    } else {
      __builtin_trap();
    }
  }
  const float s = session.sensitivity();
  if (!(s >= spnav::kMinSensitivity && s <= spnav::kMaxSensitivity)) __builtin_trap();
  if (session.name().size() > 256) __builtin_trap();
  return 0;
}
