#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "markerservo/core/enum_names.hpp"
#include "markerservo/core/sink_settings.hpp"
#include "markerservo/servo/servo_settings.hpp"

namespace markerservo {
namespace {

enum class Fruit { apple, pear, plum };

constexpr std::array<EnumName<Fruit>, 3> enum_names(Fruit) {
  return {{{Fruit::apple, "apple"}, {Fruit::pear, "pear"}, {Fruit::plum, "Plum tree"}}};
}

// Tables enum_names_valid() must reject.
enum class Twice { a, b };
constexpr std::array<EnumName<Twice>, 2> enum_names(Twice) {
  return {{{Twice::a, "a"}, {Twice::a, "b"}}};
}
enum class SameName { a, b };
constexpr std::array<EnumName<SameName>, 2> enum_names(SameName) {
  return {{{SameName::a, "x"}, {SameName::b, "x"}}};
}
enum class Unnamed { a };
constexpr std::array<EnumName<Unnamed>, 1> enum_names(Unnamed) { return {{{Unnamed::a, ""}}}; }

// What the helpers do, at compile time where they are constexpr.
static_assert(enum_name(Fruit::pear) == "pear");
static_assert(parse_enum<Fruit>("plum") == std::nullopt);
static_assert(parse_enum<Fruit>("Plum tree") == Fruit::plum);
static_assert(enum_names_valid<Fruit>());
static_assert(!enum_names_valid<Twice>());
static_assert(!enum_names_valid<SameName>());
static_assert(!enum_names_valid<Unnamed>());
static_assert(NamedEnum<Fruit>);
static_assert(!NamedEnum<int>);
enum class NoTable { a };
static_assert(!NamedEnum<NoTable>);

TEST(EnumNames, NameParseAndList) {
  EXPECT_EQ(enum_name(Fruit::apple), "apple");
  EXPECT_EQ(enum_name(Fruit::plum), "Plum tree");
  EXPECT_EQ(parse_enum<Fruit>("pear"), Fruit::pear);
  // Exact names only: no case folding, no trimming, no prefixes.
  EXPECT_EQ(parse_enum<Fruit>("Pear"), std::nullopt);
  EXPECT_EQ(parse_enum<Fruit>(" pear"), std::nullopt);
  EXPECT_EQ(parse_enum<Fruit>("pea"), std::nullopt);
  EXPECT_EQ(parse_enum<Fruit>(""), std::nullopt);
  EXPECT_EQ(enum_name_list<Fruit>(), (std::vector<std::string>{"apple", "pear", "Plum tree"}));
  EXPECT_EQ(enum_names_text<Fruit>(), "apple, pear, Plum tree");
  EXPECT_EQ(enum_names_text<Fruit>(" | "), "apple | pear | Plum tree");
  const auto map = enum_name_map<Fruit>();
  ASSERT_EQ(map.size(), 3u);
  EXPECT_EQ(map[1].first, "pear");
  EXPECT_EQ(map[1].second, Fruit::pear);
}

TEST(EnumNames, AValueOutsideTheTableHasNoName) {
  EXPECT_EQ(enum_name(static_cast<Fruit>(7)), "?");
}

// Every value of every table reads back as itself, and the messages list the names in the
// order the configuration's errors give them.
template <NamedEnum E>
void expect_round_trip() {
  for (const auto& [value, name] : enum_names(E{})) {
    EXPECT_EQ(enum_name(value), name);
    EXPECT_EQ(parse_enum<E>(name), value) << name;
  }
}

TEST(EnumNames, TheSettingsTablesRoundTrip) {
  expect_round_trip<LawKind>();
  expect_round_trip<InteractionAt>();
  expect_round_trip<DepthMode>();
  expect_round_trip<UdpFormat>();
  EXPECT_EQ(enum_names_text<LawKind>(), "triangles, least_squares, pose, geometric");
  EXPECT_EQ(enum_names_text<InteractionAt>(), "current, desired, mean");
  EXPECT_EQ(enum_names_text<DepthMode>(), "measured, per_marker, constant");
  EXPECT_EQ(enum_names_text<UdpFormat>(), "json, binary");
  EXPECT_EQ(enum_name(DepthMode::measured), "measured");
}

}  // namespace
}  // namespace markerservo
