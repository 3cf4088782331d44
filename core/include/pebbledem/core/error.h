#pragma once
// The one exception type for a user's mistake (a bad file, a bad value, a missing input).
// The command turns it into a single line on stderr and exit code 1. Broken invariants are not
// user mistakes: they use PEBBLEDEM_CHECK (check.h) and abort.

#include <stdexcept>
#include <string>
#include <string_view>

namespace pebbledem {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}

  // "<source>: <field> = <value>: expected <expected>", the form every input check uses so a
  // person sees at once which file, which field, what was there and what should be.
  static Error BadValue(std::string_view source,
                        std::string_view field,
                        std::string_view value,
                        std::string_view expected);
  // "<source>: <field>: <what>", for a missing or malformed field with no value to show.
  static Error BadField(std::string_view source, std::string_view field, std::string_view what);
  // "<source>: <what>", for a whole file that cannot be read or parsed.
  static Error BadFile(std::string_view source, std::string_view what);
};

}  // namespace pebbledem
