#include "pebbledem/core/names.h"

#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "pebbledem/core/error.h"

namespace pebbledem {

void CheckSafeId(std::string_view source, std::string_view field, std::string_view id) {
  bool ok = !id.empty() && id.size() <= 100 && id.front() != '.';
  for (char c : id) {
    ok = ok && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                c == '.' || c == '_' || c == '-');
  }
  if (!ok) {
    std::string shown;
    for (char c : id) {  // the value as printable ASCII, whatever it holds
      shown += (c >= 32 && c < 127 && c != '"')
                   ? std::string(1, c)
                   : fmt::format("\\x{:02x}", static_cast<unsigned char>(c));
    }
    throw Error::BadValue(source,
                          field,
                          fmt::format("\"{}\"", shown),
                          "1 to 100 letters, digits, '.', '_' or '-', not starting with '.' (it "
                          "becomes a file name)");
  }
}

void CheckIdNotReserved(std::string_view source,
                        std::string_view field,
                        std::string_view id,
                        const std::vector<std::string>& reserved) {
  if (std::find(reserved.begin(), reserved.end(), id) == reserved.end()) return;
  std::vector<std::string> sorted = reserved;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  throw Error::BadValue(
      source,
      field,
      fmt::format("\"{}\"", id),
      fmt::format("a name other than {} (the output folder's own files)", fmt::join(sorted, ", ")));
}

void CheckInsidePath(std::string_view source,
                     std::string_view field,
                     const std::filesystem::path& path) {
  bool ok = !path.empty() && !path.is_absolute() && !path.has_root_name();
  for (const auto& part : path) ok = ok && part != "..";
  if (!ok) {
    throw Error::BadValue(source,
                          field,
                          fmt::format("\"{}\"", path.string()),
                          "a relative path inside its folder (no leading '/', no '..')");
  }
}

}  // namespace pebbledem
