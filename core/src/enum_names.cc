#include "pebbledem/core/enum_names.h"

#include <fmt/format.h>

#include "pebbledem/core/error.h"

namespace pebbledem {

void ThrowUnknownName(std::string_view what,
                      std::string_view name,
                      const std::vector<std::string>& names) {
  std::string expected;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) expected += i + 1 == names.size() ? " or " : ", ";
    expected += fmt::format("\"{}\"", names[i]);
  }
  throw Error(fmt::format("unknown {} \"{}\": expected {}", what, name, expected));
}

}  // namespace pebbledem
