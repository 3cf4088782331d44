#include "pebbledem/report/figure.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

extern char** environ;

namespace pebbledem::report {
namespace fs = std::filesystem;

namespace {

// A gnuplot string literal.
std::string Quote(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string With(Style style) {
  switch (style) {
    case Style::kLines:
      return "lines lw 2";
    case Style::kPoints:
      return "points pt 7 ps 0.8";
    case Style::kLinesPoints:
      return "linespoints lw 2 pt 7 ps 0.8";
    case Style::kDashed:
      return "lines lw 2 dt 2";
  }
  return "lines";
}

std::string Data(const Figure& f) {
  std::ostringstream out;
  for (std::size_t s = 0; s < f.series.size(); ++s) {
    out << "# " << f.series[s].title << "\n";
    for (std::size_t i = 0; i < f.series[s].x.size(); ++i) {
      out << fmt::format("{:.9g} {:.9g}\n", f.series[s].x[i], f.series[s].y[i]);
    }
    out << "\n\n";
  }
  return out.str();
}

std::string Script(const Figure& f, const fs::path& folder) {
  std::ostringstream gp;
  const std::string dat = (folder / (f.name + ".dat")).string();
  gp << "set encoding utf8\n";
  gp << "set terminal svg size 800,560 dynamic noenhanced font 'Helvetica,14' background "
        "rgb 'white'\n";
  gp << "set output " << Quote((folder / (f.name + ".svg.part")).string()) << "\n";
  gp << "set title " << Quote(f.title) << "\n";
  if (f.polar) {
    gp << "set polar\nset angles degrees\nset size square\nunset border\nunset xtics\n"
          "unset ytics\nset grid polar 30\nunset rtics\nset rrange [0:*]\nset key below\n";
  } else {
    gp << "set xlabel " << Quote(f.x_label) << "\nset ylabel " << Quote(f.y_label) << "\n";
    gp << "set grid\nset key top left box opaque\n";
  }
  if (f.x_range) gp << fmt::format("set xrange [{}:{}]\n", f.x_range->first, f.x_range->second);
  if (f.y_range) gp << fmt::format("set yrange [{}:{}]\n", f.y_range->first, f.y_range->second);
  for (std::size_t n = 0; n < f.notes.size(); ++n) {
    gp << fmt::format("set label {} {} at graph 0.03, graph {} left front\n",
                      n + 1,
                      Quote(f.notes[n]),
                      0.72 - 0.06 * static_cast<double>(n));
  }
  gp << "plot ";
  for (std::size_t s = 0; s < f.series.size(); ++s) {
    gp << (s ? ", \\\n     " : "") << Quote(dat) << " index " << s << " using 1:2 with "
       << With(f.series[s].style) << " title " << Quote(f.series[s].title);
  }
  gp << "\nset terminal pngcairo size 1600,1120 noenhanced font 'Helvetica,26' background "
        "rgb 'white'\n";
  gp << "set output " << Quote((folder / (f.name + ".png.part")).string()) << "\nreplot\n";
  gp << "set output\n";
  return gp.str();
}

// Runs gnuplot on the script; its messages go to `log`. Returns the exit status (-1: not run).
int RunGnuplot(const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  const std::string program = GnuplotProgram();
  std::vector<std::string> args = {program, script.string()};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

}  // namespace

std::string GnuplotProgram() {
  const char* env = std::getenv("PEBBLEDEM_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

void Draw(const Figure& f, const fs::path& folder) {
  if (f.series.empty()) throw Error(fmt::format("figure {}: no series to draw", f.name));
  for (const Series& s : f.series) {
    if (s.x.empty() || s.x.size() != s.y.size()) {
      throw Error(
          fmt::format("figure {}: series '{}' has {} x and {} y values: expected as many "
                      "of each, at least one",
                      f.name,
                      s.title,
                      s.x.size(),
                      s.y.size()));
    }
  }
  fs::create_directories(folder);
  WriteTextAtomically(folder / (f.name + ".dat"), Data(f));
  const fs::path script = folder / (f.name + ".gp");
  WriteTextAtomically(script, Script(f, folder));
  const fs::path log = folder / (f.name + ".log");
  const int status = RunGnuplot(script, log);
  std::string messages;
  {
    std::ifstream in(log);
    std::ostringstream all;
    all << in.rdbuf();
    messages = all.str();
  }
  std::error_code ec;
  fs::remove(log, ec);
  if (status == -1) {
    throw Error(
        fmt::format("figure {}: cannot run '{}': install gnuplot (Debian package "
                    "gnuplot-nox) or set PEBBLEDEM_GNUPLOT",
                    f.name,
                    GnuplotProgram()));
  }
  if (status != 0) {
    throw Error(fmt::format("figure {}: gnuplot failed (exit {}): {}", f.name, status, messages));
  }
  for (const char* ext : {".svg", ".png"}) {
    fs::rename(folder / (f.name + ext + std::string(".part")), folder / (f.name + ext));
  }
}

}  // namespace pebbledem::report
