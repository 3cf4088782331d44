#pragma once
// One table of an enum's names, written once: its conversion to text, its parsing with a
// refusal that lists the choices, and the choices a configuration reader or the command line
// offers all come from the same entries.
//
//   inline constexpr EnumNames<Levelling, 3> kLevellingNames{
//       "levelling", {{{Levelling::kLid, "lid"}, {Levelling::kTop, "top"}, ...}}};
//   kLevellingNames.Name(Levelling::kLid);  // "lid"
//   kLevellingNames.Parse("lid");           // Levelling::kLid; "x": pebbledem::Error
//   kLevellingNames.Names();                // {"lid", "top", ...}, for the readers' choices

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pebbledem {

// Throws pebbledem::Error: unknown WHAT "NAME": expected "a", "b" or "c".
[[noreturn]] void ThrowUnknownName(std::string_view what,
                                   std::string_view name,
                                   const std::vector<std::string>& names);

template <typename E, std::size_t N>
class EnumNames {
 public:
  using Entry = std::pair<E, std::string_view>;
  // `what` names the kind of value in a refusal ("levelling", "clump builder").
  constexpr EnumNames(std::string_view what, std::array<Entry, N> entries)
      : what_(what), entries_(entries) {}

  constexpr std::string_view Name(E value) const {
    for (const Entry& e : entries_) {
      if (e.first == value) return e.second;
    }
    return "?";  // a value outside the enum's declared ones
  }
  E Parse(std::string_view name) const {
    for (const Entry& e : entries_) {
      if (e.second == name) return e.first;
    }
    ThrowUnknownName(what_, name, Names());
  }
  std::vector<std::string> Names() const {
    std::vector<std::string> out;
    for (const Entry& e : entries_) out.emplace_back(e.second);
    return out;
  }
  std::array<E, N> Values() const {
    std::array<E, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = entries_[i].first;
    return out;
  }

 private:
  std::string_view what_;
  std::array<Entry, N> entries_;
};

}  // namespace pebbledem
