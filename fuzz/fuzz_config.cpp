// libFuzzer target: arbitrary text as a configuration file for parse_config, which must
// return a Config or throw markerservo::Error (the CLI's exit 2), never crash, hang or throw
// anything else; a Config it returns must survive to_yaml and parse back equal.
// Build and run with scripts/fuzz.sh SECONDS fuzz_config.
#include <cstddef>
#include <cstdint>
#include <string>

#include "markerservo/config/config.hpp"
#include "markerservo/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  markerservo::Config config;
  try {
    config = markerservo::parse_config(text, "fuzz");
  } catch (const markerservo::Error&) {
    return 0;  // refused with a message: the contract
  }
  // Anything else escaping (yaml-cpp's own exceptions, std::out_of_range ...) is a crash of
  // the CLI, and libFuzzer reports it as one.
  if (markerservo::parse_config(markerservo::to_yaml(config), "round trip") != config) {
    __builtin_trap();
  }
  return 0;
}
