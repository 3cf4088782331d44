#pragma once
// Progress display for long work: on a terminal, one bar redrawn in place with rate and time
// left; elsewhere (a log file, CI) a plain line at most every `plain_interval_s`.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace pebbledem {

struct ProgressOptions {
  std::FILE* out = stderr;        // where to draw
  bool quiet = false;             // draw nothing
  double plain_interval_s = 5.0;  // seconds between plain lines when `out` is not a terminal
  int bar_width = 30;             // characters of the bar on a terminal
};

// "label [#########.........] 30/100 (30%) 12.5 steps/s, 5.6 s left". Pure, for tests.
std::string FormatProgress(const std::string& label,
                           const std::string& unit,
                           std::uint64_t done,
                           std::uint64_t total,
                           double elapsed_s,
                           int bar_width);

class Progress {
 public:
  Progress(std::string label, std::string unit, std::uint64_t total, ProgressOptions options = {});
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Advance(std::uint64_t n = 1);
  void Set(std::uint64_t done);
  // Draws the final state and ends the line. Called by the destructor if not before.
  void Finish();

 private:
  void Draw(bool force);

  std::string label_;
  std::string unit_;
  std::uint64_t total_;
  std::uint64_t done_ = 0;
  ProgressOptions options_;
  bool is_terminal_;
  bool finished_ = false;
  bool drawn_any_ = false;        // a line has been drawn
  std::uint64_t drawn_done_ = 0;  // the count the last line showed
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace pebbledem
