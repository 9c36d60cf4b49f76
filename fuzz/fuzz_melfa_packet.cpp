// libFuzzer target: the MXT packet decoder must take any datagram without crashing, reading
// out of bounds or overflowing, and what it accepts must encode back to the same header bytes
// and decode again to the same packet.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "markerservo/sinks/melfa_packet.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace markerservo::mxt;
  for (Direction d : {Direction::to_controller, Direction::to_pc}) {
    const Decoded decoded = decode(std::span<const std::uint8_t>(data, size), d);
    if ((decoded.status == DecodeStatus::ok) != decoded.packet.has_value()) std::abort();
    if (!decoded.packet) continue;
    if (size != kPacketSize) std::abort();
    const auto bytes = encode(*decoded.packet, d);
    // Blocks of type none are not read, so only the typed fields must survive: decode the
    // re-encoded bytes and compare the packets.
    const Decoded again = decode(bytes, d);
    if (!again.packet || !(*again.packet == *decoded.packet)) std::abort();
    // Every header byte survives exactly.
    if (std::memcmp(bytes.data(), data, 8) != 0 ||
        std::memcmp(bytes.data() + 48, data + 48, 16) != 0) {
      std::abort();
    }
    for (std::size_t off : kOffExtra) {
      if (std::memcmp(bytes.data() + off, data + off, 4) != 0) std::abort();
    }
  }
  return 0;
}
