#pragma once
// Another program run as a child process (gnuplot, LIGGGHTS under mpirun, pebbledem itself for a
// study's runs), its output going to a log file.

#include <filesystem>
#include <string>
#include <vector>

namespace pebbledem {

struct ProgramRun {
  std::vector<std::string> arguments;    // arguments[0]: the program, looked up on the PATH
  std::filesystem::path log = {};        // stdout and stderr both go here
  bool append = false;                   // append to the log rather than truncate it
  std::filesystem::path directory = {};  // working directory (empty: this process's)
};

// Runs the program and waits for it. Returns its exit status, 128 + the signal if a signal
// ended it, or -1 if it could not be started (not installed, not executable). Throws
// pebbledem::Error if waiting for it fails.
int RunProgram(const ProgramRun& run);

}  // namespace pebbledem
