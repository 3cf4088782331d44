#include "pebbledem/report/figure.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/process.h"

namespace pebbledem::report {
namespace fs = std::filesystem;

namespace {

// A gnuplot string literal taken as it is: single-quoted, because inside double quotes gnuplot
// runs what stands between backquotes (a folder named a`cmd`b, a title from a file) and reads
// backslash escapes; inside single quotes only a quote is special, and it is doubled. A line
// break is joined in as "\n" by gnuplot's string concatenation ('a'."\n".'b').
std::string Quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\n') {
      out += "'.\"\\n\".'";
      continue;
    }
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + "'";
}

bool IsVectors(Style style) {
  return style == Style::kSegments || style == Style::kArrows;
}

std::string With(const Series& s) {
  std::string with;
  double width = 2.0;
  switch (s.style) {
    case Style::kLines:
      with = "lines";
      break;
    case Style::kPoints:
      with = "points pt 7";
      width = 0.0;
      break;
    case Style::kLinesPoints:
      with = "linespoints pt 7";
      break;
    case Style::kDashed:
      with = "lines dt 2";
      break;
    case Style::kSegments:
      with = "vectors nohead";
      width = 1.0;
      break;
    case Style::kArrows:
      with = "vectors head filled size screen 0.008,20";
      width = 1.0;
      break;
  }
  if (s.style == Style::kPoints || s.style == Style::kLinesPoints) {
    with += fmt::format(" ps {:.3g}", s.point_size > 0.0 ? s.point_size : 0.8);
  }
  if (s.line_width > 0.0) width = s.line_width;
  if (width > 0.0) with += fmt::format(" lw {:.3g}", width);
  if (!s.color.empty()) with += " lc rgb '" + s.color + "'";
  return with;
}

std::string Data(const Figure& f) {
  std::ostringstream out;
  for (std::size_t s = 0; s < f.series.size(); ++s) {
    const Series& series = f.series[s];
    out << "# " << series.title << "\n";
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      out << fmt::format("{:.9g} {:.9g}", series.x[i], series.y[i]);
      if (IsVectors(series.style)) out << fmt::format(" {:.9g} {:.9g}", series.dx[i], series.dy[i]);
      out << "\n";
    }
    out << "\n\n";
  }
  return out.str();
}

// Its files by name alone: gnuplot runs in the figure's folder (RunGnuplot), and the script still
// works once that folder is moved (a report is drawn in a staging folder) or copied.
std::string Script(const Figure& f) {
  std::ostringstream gp;
  const std::string dat = f.name + ".dat";
  gp << "set encoding utf8\n";
  gp << fmt::format(
      "set terminal svg size {},{} dynamic noenhanced font 'Helvetica,14' background "
      "rgb 'white'\n",
      f.width_px,
      f.height_px);
  gp << "set output " << Quote(f.name + ".svg.part") << "\n";
  std::string title = f.title;
  const bool notes_in_title = f.equal_axes || f.polar;  // no corner free of data
  if (notes_in_title) {
    for (const std::string& note : f.notes) title += "\n" + note;
  }
  gp << "set title " << Quote(title) << "\n";
  if (f.polar) {
    gp << "set polar\nset angles degrees\nset size square\nunset border\nunset xtics\n"
          "unset ytics\nset grid polar 30\nunset rtics\nset rrange [0:*]\nset key below\n";
  } else {
    gp << "set xlabel " << Quote(f.x_label) << "\nset ylabel " << Quote(f.y_label) << "\n";
    gp << "set grid\n";
    gp << (f.equal_axes ? "set key below horizontal\n" : "set key top left box opaque\n");
  }
  if (f.equal_axes) gp << "set size ratio -1\n";
  if (f.x_range) gp << fmt::format("set xrange [{}:{}]\n", f.x_range->first, f.x_range->second);
  if (f.y_range) gp << fmt::format("set yrange [{}:{}]\n", f.y_range->first, f.y_range->second);
  for (std::size_t n = 0; n < (notes_in_title ? 0 : f.notes.size()); ++n) {
    gp << fmt::format("set label {} {} at graph 0.03, graph {} left front\n",
                      n + 1,
                      Quote(f.notes[n]),
                      0.72 - 0.06 * static_cast<double>(n));
  }
  gp << "plot ";
  for (std::size_t s = 0; s < f.series.size(); ++s) {
    const Series& series = f.series[s];
    gp << (s ? ", \\\n     " : "") << Quote(dat) << " index " << s << " using "
       << (IsVectors(series.style) ? "1:2:3:4" : "1:2") << " with " << With(series) << " title "
       << Quote(series.title);
  }
  gp << fmt::format(
      "\nset terminal pngcairo size {},{} noenhanced font 'Helvetica,26' background "
      "rgb 'white'\n",
      2 * f.width_px,
      2 * f.height_px);
  gp << "set output " << Quote(f.name + ".png.part") << "\nreplot\n";
  gp << "set output\n";
  return gp.str();
}

// Runs gnuplot on the script; its messages go to `log`. Returns the exit status (-1: not run).
int RunGnuplot(const fs::path& script, const fs::path& log) {
  std::string program = GnuplotProgram();  // a path is taken from here, not from the folder
  if (program.find('/') != std::string::npos) program = fs::absolute(program).string();
  return RunProgram({.arguments = {program, script.filename().string()},
                     .log = log,
                     .directory = fs::absolute(script.parent_path())});
}

}  // namespace

std::string GnuplotProgram() {
  const char* env = std::getenv("PEBBLEDEM_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

void Draw(const Figure& f, const fs::path& folder) {
  if (f.series.empty()) throw Error(fmt::format("figure {}: no series to draw", f.name));
  for (const Series& s : f.series) {
    const bool vectors = IsVectors(s.style);
    if (vectors && (s.dx.size() != s.x.size() || s.dy.size() != s.x.size())) {
      throw Error(fmt::format(
          "figure {}: series '{}' draws segments from {} points but has {} dx and {} dy values: "
          "expected one of each per point",
          f.name,
          s.title,
          s.x.size(),
          s.dx.size(),
          s.dy.size()));
    }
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
  WriteTextAtomically(script, Script(f));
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
