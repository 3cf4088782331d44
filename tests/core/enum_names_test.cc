#include "pebbledem/core/enum_names.h"

#include <gtest/gtest.h>

#include "../test_support.h"

namespace {

enum class Colour { kRed, kGreen, kBlue };
constexpr pebbledem::EnumNames<Colour, 3> kColourNames{
    "colour", {{{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}}};

TEST(EnumNames, EveryValueGoesToItsNameAndBack) {
  for (Colour c : kColourNames.Values()) EXPECT_EQ(kColourNames.Parse(kColourNames.Name(c)), c);
  static_assert(kColourNames.Name(Colour::kGreen) == "green");
  EXPECT_EQ(kColourNames.Names(), (std::vector<std::string>{"red", "green", "blue"}));
  EXPECT_EQ(kColourNames.Name(static_cast<Colour>(7)), "?");
}

TEST(EnumNames, AnUnknownNameIsRefusedWithTheChoices) {
  EXPECT_EQ(pebbledem::testing::ErrorOf([] { kColourNames.Parse("Red"); }),
            "unknown colour \"Red\": expected \"red\", \"green\" or \"blue\"");
  constexpr pebbledem::EnumNames<Colour, 1> kOne{"colour", {{{Colour::kRed, "red"}}}};
  EXPECT_EQ(pebbledem::testing::ErrorOf([&] { kOne.Parse(""); }),
            "unknown colour \"\": expected \"red\"");
}

}  // namespace
