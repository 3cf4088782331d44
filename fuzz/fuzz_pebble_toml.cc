// libFuzzer target: pebbledem::fuzz::ReadPebbleToml (readers.h), on every input libFuzzer makes.
#include "readers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pebbledem::fuzz::ReadPebbleToml(data, size);
  return 0;
}
