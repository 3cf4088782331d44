#include "pebbledem/core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace pebbledem {

namespace {
std::string FormatSeconds(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 60.0) return fmt::format("{:.1f} s", s);
  if (s < 3600.0)
    return fmt::format("{:.0f} min {:02.0f} s", std::floor(s / 60.0), std::fmod(s, 60.0));
  return fmt::format("{:.0f} h {:02.0f} min", std::floor(s / 3600.0), std::fmod(s, 3600.0) / 60.0);
}
}  // namespace

std::string FormatProgress(const std::string& label,
                           const std::string& unit,
                           std::uint64_t done,
                           std::uint64_t total,
                           double elapsed_s,
                           int bar_width) {
  const double fraction =
      total == 0 ? 1.0 : std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
  const double rate = elapsed_s > 0.0 ? static_cast<double>(done) / elapsed_s : 0.0;
  const double left_s = rate > 0.0 ? static_cast<double>(total > done ? total - done : 0) / rate
                                   : std::numeric_limits<double>::infinity();
  std::string bar;
  if (bar_width > 0) {
    const int filled = static_cast<int>(std::lround(fraction * bar_width));
    bar.push_back('[');
    bar.append(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(bar_width - filled), '.');
    bar.append("] ");
  }
  return fmt::format("{} {}{}/{} ({:.0f}%) {:.3g} {}/s, {} left",
                     label,
                     bar,
                     done,
                     total,
                     100.0 * fraction,
                     rate,
                     unit,
                     FormatSeconds(left_s));
}

Progress::Progress(std::string label,
                   std::string unit,
                   std::uint64_t total,
                   ProgressOptions options)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      options_(options),
      is_terminal_(options.out != nullptr && ::isatty(::fileno(options.out)) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  Finish();
}

void Progress::Advance(std::uint64_t n) {
  Set(done_ + n);
}

void Progress::Set(std::uint64_t done) {
  done_ = done;
  Draw(false);
}

void Progress::Finish() {
  if (finished_) return;
  finished_ = true;
  Draw(true);
  if (!options_.quiet && options_.out != nullptr && is_terminal_) std::fputc('\n', options_.out);
}

void Progress::Draw(bool force) {
  if (options_.quiet || options_.out == nullptr) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_draw_).count();
  const double interval = is_terminal_ ? 0.1 : options_.plain_interval_s;
  if (!force && since_last < interval) return;
  // Finish right after a plain line of the same count: that line already said it.
  if (force && !is_terminal_ && drawn_any_ && drawn_done_ == done_) return;
  last_draw_ = now;
  drawn_any_ = true;
  drawn_done_ = done_;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const std::string line =
      FormatProgress(label_, unit_, done_, total_, elapsed, is_terminal_ ? options_.bar_width : 0);
  if (is_terminal_) {
    std::fprintf(options_.out, "\r%s\x1b[K", line.c_str());
  } else {
    std::fprintf(options_.out, "%s\n", line.c_str());
  }
  std::fflush(options_.out);
}

}  // namespace pebbledem
