// The command line's shared validator (cli.h).
#include "cli.h"

#include <cmath>
#include <exception>
#include <string>

#include <fmt/format.h>

#include "pebbledem/core/csv.h"

namespace pebbledem::app {

CLI::Validator NumberFrom(double low, bool inclusive) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<double> parsed = ParseFiniteNumber(text);
        if (!parsed) return fmt::format("{} is not a number", text);
        const double v = *parsed;
        if (inclusive ? v < low : v <= low) {
          return fmt::format(
              "{} is not a number {} {}", text, inclusive ? "of at least" : "above", low);
        }
        return std::string();
      },
      inclusive ? "NUMBER >= 0" : "NUMBER > 0");
}

}  // namespace pebbledem::app
