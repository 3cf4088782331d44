// The command line's shared validator (cli.h).
#include "cli.h"

#include <cmath>
#include <exception>
#include <string>

#include <fmt/format.h>

namespace pebbledem::app {

CLI::Validator NumberFrom(double low, bool inclusive) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size() || !std::isfinite(v)) {
          return fmt::format("{} is not a number", text);
        }
        if (inclusive ? v < low : v <= low) {
          return fmt::format(
              "{} is not a number {} {}", text, inclusive ? "of at least" : "above", low);
        }
        return std::string();
      },
      inclusive ? "NUMBER >= 0" : "NUMBER > 0");
}

}  // namespace pebbledem::app
