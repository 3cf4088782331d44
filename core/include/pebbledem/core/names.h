#pragma once
// Names read from files (a pebble id, a clump id, a path in an index) are untrusted: they are
// checked here before they become file names or paths.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace pebbledem {

// An id that becomes a file or folder name: 1 to 100 of the letters A-Z, a-z, the digits and
// '.', '_', '-', not starting with '.' (no "..", no hidden file, no separator). Throws
// pebbledem::Error naming `source`, `field` and the value.
void CheckSafeId(std::string_view source, std::string_view field, std::string_view id);

// An id that is not one of `reserved`: the names a folder holds for itself, that an id would
// collide with as a file or folder name (a pebble "summary.csv" beside contours/summary.csv, a
// clump "library" whose library.json would be the index). Throws pebbledem::Error naming
// `source`, `field`, the value and the reserved names.
void CheckIdNotReserved(std::string_view source,
                        std::string_view field,
                        std::string_view id,
                        const std::vector<std::string>& reserved);

// A path that must stay inside the folder it is relative to: not empty, not absolute, no ".."
// component. Throws pebbledem::Error naming `source`, `field` and the value.
void CheckInsidePath(std::string_view source,
                     std::string_view field,
                     const std::filesystem::path& path);

}  // namespace pebbledem
