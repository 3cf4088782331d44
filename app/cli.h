#pragma once
// The command line: each subcommand registers its options in its own file (AddProcessCommand in
// process.cc, AddExportCommand and AddImportCommand in meshes.cc, AddSimulateCommand and
// AddDemoCommand in commands.cc, AddCalibrateCommand and AddStudyCommand in
// study_commands.cc, AddReportCommand in report_command.cc), and main runs the one given.

#include <functional>

#include <CLI/CLI.hpp>

#include "commands.h"

namespace pebbledem::app {

// A registered subcommand: its node in the command line, and how to run it once the line is
// parsed (its options are held by the function).
struct Subcommand {
  CLI::App* cli = nullptr;
  std::function<int(const Context&)> run;
};

Subcommand AddProcessCommand(CLI::App& app);
Subcommand AddExportCommand(CLI::App& app);
Subcommand AddImportCommand(CLI::App& app);
Subcommand AddSimulateCommand(CLI::App& app);
Subcommand AddCalibrateCommand(CLI::App& app);
Subcommand AddStudyCommand(CLI::App& app);
Subcommand AddReportCommand(CLI::App& app);
Subcommand AddDemoCommand(CLI::App& app);

// A number at or above `low` (`inclusive`), or above it, with a one-clause message: CLI11's
// PositiveNumber and NonNegativeNumber print the end of their range, 1.8e308, in 300 digits.
CLI::Validator NumberFrom(double low, bool inclusive);

}  // namespace pebbledem::app
