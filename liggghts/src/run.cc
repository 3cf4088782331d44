// Running a deck with LIGGGHTS, under mpirun (liggghts.h).

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/error.h"
#include "pebbledem/core/process.h"
#include "pebbledem/liggghts/liggghts.h"

namespace pebbledem::liggghts {
namespace fs = std::filesystem;

namespace {

std::string Program(const std::string& given, const char* variable, const char* name) {
  if (!given.empty()) return given;
  const char* env = std::getenv(variable);
  return env && *env ? env : name;
}

// `program` as found on the PATH (or as given, if it names a file); empty if it is not there.
fs::path FindProgram(const std::string& program) {
  if (program.find('/') != std::string::npos) {
    return ::access(program.c_str(), X_OK) == 0 ? fs::path(program) : fs::path();
  }
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

// The first line of `file` that starts with "ERROR", or empty.
std::string FirstError(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("ERROR", 0) == 0) return line;
  }
  return "";
}

bool Finished(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("pebbledem: finished", 0) == 0) return true;
  }
  return false;
}

}  // namespace

void RunDeck(const fs::path& folder, const RunOptions& options) {
  const fs::path deck = folder / "in.pebbledem";
  if (!fs::is_regular_file(deck))
    throw Error::BadFile(deck.string(), "not found: write the deck first");
  const std::string liggghts = Program(options.liggghts, "PEBBLEDEM_LIGGGHTS", "liggghts");
  const std::string mpirun = Program(options.mpirun, "PEBBLEDEM_MPIRUN", "mpirun");
  if (FindProgram(liggghts).empty()) {
    throw Error(
        fmt::format("LIGGGHTS is not installed ('{}' not found): install the Debian "
                    "packages liggghts and openmpi-bin, or set PEBBLEDEM_LIGGGHTS",
                    liggghts));
  }
  std::vector<std::string> args;
  if (options.processes > 1) {
    if (FindProgram(mpirun).empty()) {
      throw Error(
          fmt::format("mpirun is not installed ('{}' not found): install the Debian "
                      "package openmpi-bin, set PEBBLEDEM_MPIRUN, or run with one process",
                      mpirun));
    }
    args = {mpirun};
    if (::geteuid() == 0) args.emplace_back("--allow-run-as-root");  // Open MPI refuses root
    args.insert(args.end(), {"--oversubscribe", "-np", std::to_string(options.processes)});
  }
  args.insert(args.end(), {liggghts, "-in", "in.pebbledem", "-log", "log.liggghts"});
  const fs::path out = folder / "liggghts.out";
  const int rc = RunProgram({.arguments = args, .log = out, .directory = folder});
  if (rc == -1) throw Error(fmt::format("cannot start {}", args.front()));
  std::string error = FirstError(out);
  if (error.empty()) error = FirstError(folder / "log.liggghts");
  if (rc != 0 || !error.empty()) {
    throw Error(fmt::format("LIGGGHTS stopped (exit {}) on {}: {} (its output: {})",
                            rc,
                            deck.string(),
                            error.empty() ? "no ERROR line; see the output" : error,
                            out.string()));
  }
  if (!Finished(out)) {
    throw Error(fmt::format(
        "LIGGGHTS ended before the end of {} (its output: {})", deck.string(), out.string()));
  }
}

}  // namespace pebbledem::liggghts
