// Links pebbledem::solver alone; tests/linkage/check_linkage.sh inspects what it loads.
#include <cstdio>

#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/contact_law.h"

int main() {
  const pebbledem::solver::CompressionTestOptions options;
  options.Validate("probe");
  std::printf("%g\n", pebbledem::solver::ContactDuration(1.0, options.kn_N_per_m));
  return 0;
}
