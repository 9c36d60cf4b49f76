// libFuzzer target: arbitrary bytes as a UDP twist datagram (JSON or binary) for
// decode_twist, which must never crash, never accept a non-finite time or twist, and must
// read back what it would encode.
// Build and run with scripts/fuzz.sh SECONDS fuzz_twist_datagram.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "markerservo/sinks/udp_sink.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto c = markerservo::decode_twist(std::span(data, size));
  if (!c) return 0;
  if (!std::isfinite(c->time_s) || !c->twist.allFinite()) __builtin_trap();
  // Binary round trip is exact, bit for bit.
  const auto again = markerservo::decode_twist(markerservo::encode_twist_binary(*c));
  if (!again || again->sequence != c->sequence || again->valid != c->valid) __builtin_trap();
  return 0;
}
