// libFuzzer target: pebbledem::fuzz::ReadContoursFiles (readers.h), on every input libFuzzer
// makes: a pebble's contours folder with one file replaced. With PEBBLEDEM_FUZZ_WRITE_SEEDS=FOLDER
// it writes the corpus's first inputs there and exits (fuzz/run.sh does).
#include <cstdio>
#include <cstdlib>

#include "readers.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* folder = std::getenv("PEBBLEDEM_FUZZ_WRITE_SEEDS")) {
    std::printf("%d seeds written\n", pebbledem::fuzz::WriteContoursSeeds(folder));
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pebbledem::fuzz::ReadContoursFiles(data, size);
  return 0;
}
