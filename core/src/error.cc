#include "pebbledem/core/error.h"

#include <cstdio>
#include <cstdlib>

#include <fmt/format.h>

#include "pebbledem/core/check.h"

namespace pebbledem {

Error Error::BadValue(std::string_view source,
                      std::string_view field,
                      std::string_view value,
                      std::string_view expected) {
  return Error(fmt::format("{}: {} = {}: expected {}", source, field, value, expected));
}

Error Error::BadField(std::string_view source, std::string_view field, std::string_view what) {
  return Error(fmt::format("{}: {}: {}", source, field, what));
}

Error Error::BadFile(std::string_view source, std::string_view what) {
  return Error(fmt::format("{}: {}", source, what));
}

namespace internal {

void CheckFailed(const char* file, int line, const char* condition, const char* message) {
  std::fprintf(stderr, "%s:%d: internal check failed: %s (%s)\n", file, line, condition, message);
  std::fflush(stderr);
  std::abort();
}

}  // namespace internal
}  // namespace pebbledem
