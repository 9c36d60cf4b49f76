#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace markerservo {

/// One row of an enum's name table: a value and the name the configuration file and the
/// command line use for it.
template <typename E>
struct EnumName {
  E value;
  std::string_view name;
};

/// An enum with a name table: beside the enum, `constexpr std::array<EnumName<E>, N>
/// enum_names(E)` (found by argument-dependent lookup) lists every value once, in the order
/// error messages and help texts list them. The table is the only list of the names.
template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  enum_names(e);
};

/// Whether E's table is well formed: at least one row, no empty name, no value or name twice.
/// Each table is checked with a static_assert beside it.
template <NamedEnum E>
[[nodiscard]] constexpr bool enum_names_valid() {
  const auto table = enum_names(E{});
  if (table.empty()) return false;
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (table[i].name.empty()) return false;
    for (std::size_t j = i + 1; j < table.size(); ++j) {
      if (table[i].value == table[j].value || table[i].name == table[j].name) return false;
    }
  }
  return true;
}

/// The name of `value`, e.g. enum_name(UdpFormat::binary) == "binary"; "?" for a value that
/// is not in the table (a cast out of range: a broken contract).
template <NamedEnum E>
[[nodiscard]] constexpr std::string_view enum_name(E value) {
  for (const auto& row : enum_names(value)) {
    if (row.value == value) return row.name;
  }
  return "?";
}

/// The value called `name` (exact, case-sensitive), or std::nullopt for a name not in the table.
template <NamedEnum E>
[[nodiscard]] constexpr std::optional<E> parse_enum(std::string_view name) {
  for (const auto& row : enum_names(E{})) {
    if (row.name == name) return row.value;
  }
  return std::nullopt;
}

/// The allowed names in table order, e.g. {"json", "binary"} (CLI11's IsMember takes it).
template <NamedEnum E>
[[nodiscard]] std::vector<std::string> enum_name_list() {
  std::vector<std::string> names;
  for (const auto& row : enum_names(E{})) names.emplace_back(row.name);
  return names;
}

/// The pairs (name, value) in table order (CLI11's CheckedTransformer takes it, to parse an
/// option straight into E).
template <NamedEnum E>
[[nodiscard]] std::vector<std::pair<std::string, E>> enum_name_map() {
  std::vector<std::pair<std::string, E>> map;
  for (const auto& row : enum_names(E{})) map.emplace_back(std::string(row.name), row.value);
  return map;
}

/// The allowed names joined for messages and help texts, e.g. "json, binary".
template <NamedEnum E>
[[nodiscard]] std::string enum_names_text(std::string_view separator = ", ") {
  std::string text;
  for (const auto& row : enum_names(E{})) {
    if (!text.empty()) text += separator;
    text += row.name;
  }
  return text;
}

}  // namespace markerservo
