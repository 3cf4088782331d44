// What every fuzz target shares: the input as a file (the readers take paths, as the program
// does), and the one outcome a bad input may have besides success, pebbledem::Error (the one
// line `main` prints). Any other exception, a crash, a hang, a leak or a sanitizer report is a
// finding: libFuzzer stops and keeps the input.
#pragma once

#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/core/error.h"

namespace pebbledem::fuzz {

// A folder of this process's own under the system's temporary folder, made once.
inline const std::filesystem::path& ScratchFolder() {
  static const std::filesystem::path folder = [] {
    const std::filesystem::path f =
        std::filesystem::temp_directory_path() / ("pebbledem-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(f);
    return f;
  }();
  return folder;
}

// Writes the input to `name` under ScratchFolder() (replacing the last input) and returns its path.
inline std::filesystem::path WriteInput(const std::uint8_t* data,
                                        std::size_t size,
                                        const std::string& name) {
  const std::filesystem::path file = ScratchFolder() / name;
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return file;
}

// A file's bytes (an input kept or written by a run).
inline std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs `read`: true where it refused the input with a pebbledem::Error, the expected answer to a
// bad input; any other exception goes on to the caller.
template <typename F>
bool RefusedWithError(F&& read) {
  try {
    read();
  } catch (const pebbledem::Error&) {
    return true;
  }
  return false;
}

}  // namespace pebbledem::fuzz
