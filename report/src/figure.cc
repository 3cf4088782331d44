#include "pebbledem/report/figure.h"

#include <algorithm>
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

// The Okabe-Ito palette (Okabe and Ito, 2008: distinct under the common colour-vision
// deficiencies), black last, for the series that name no colour of their own.
constexpr const char* kPalette[] = {
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000"};
constexpr int kPaletteSize = 8;

// `automatic`: the series' place among those without a colour (its palette entry, and from the
// ninth on a dash pattern as well).
std::string With(const Series& s, int automatic) {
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
  if (!s.color.empty()) {
    with += " lc rgb '" + s.color + "'";
  } else {
    with += fmt::format(" lc rgb '{}'", kPalette[automatic % kPaletteSize]);
    const int round = automatic / kPaletteSize;  // 0 for the first eight
    if (round > 0 && s.style != Style::kDashed && s.style != Style::kPoints) {
      with += fmt::format(" dt {}", 2 + round);
    }
    if (round > 0 && (s.style == Style::kPoints || s.style == Style::kLinesPoints)) {
      with.replace(with.find("pt 7"), 4, fmt::format("pt {}", 7 + 2 * round));
    }
  }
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
  // The title, and the notes under it, out of the data; the radius's quantity on a rose.
  std::vector<std::string> heading;
  if (f.show_title && !f.title.empty()) heading.push_back(f.title);
  if (f.polar && !f.y_label.empty()) heading.push_back("radius: " + f.y_label);
  for (const std::string& note : f.notes) heading.push_back(note);
  std::string title;
  for (const std::string& line : heading) title += (title.empty() ? "" : "\n") + line;
  gp << "set title " << Quote(title) << "\n";
  if (f.polar) {
    // Angle labels every 30 degrees round the rim and a radial scale along 0 degrees, in the
    // terminal's own font as every other figure's tics (a fixed 10-11 pt was a third of the
    // PNG's 26 pt: a user's trial found them too small to read).
    // The radial labels two or three (a step of 1, 2 or 5 x 10^k of at least a third of the
    // largest radius): at the terminal's font gnuplot's own step ran them into each other.
    double largest = 0.0;
    for (const Series& s : f.series) {
      for (double r : s.y) largest = std::max(largest, std::abs(r));
    }
    std::string rtics = "set rtics axis scale 0.5 format '%.2g'\nset rrange [0:*]\n";
    if (largest > 0.0 && std::isfinite(largest)) {
      const double decade = std::pow(10.0, std::floor(std::log10(largest / 3.0)));
      double step = 10.0 * decade;
      for (double m : {1.0, 2.0, 5.0}) {
        if (m * decade >= largest / 3.0) {
          step = m * decade;
          break;
        }
      }
      // The rim just outside the largest petal, where the angle labels stand (autoscaled, the
      // range would reach the next label and put the rim, and its labels, off the figure).
      rtics =
          fmt::format("set rtics axis 0,{:.6g} scale 0.5 format '%.2g'\nset rrange [0:{:.6g}]\n",
                      step,
                      1.05 * largest);
    }
    gp << "set polar\nset angles degrees\nset size square\nset border polar\nunset xtics\n"
          "unset ytics\nset grid polar 30\nset ttics 0,30,330 format '%g'\n"
       << rtics << "set key below\n";
  } else {
    gp << "set xlabel " << Quote(f.x_label) << "\nset ylabel " << Quote(f.y_label) << "\n";
    gp << "set grid\n";
    gp << "set key below horizontal\n";
  }
  if (f.log_y) gp << "set logscale y\n";
  if (f.equal_axes) gp << "set size ratio -1\n";
  if (f.x_range) gp << fmt::format("set xrange [{}:{}]\n", f.x_range->first, f.x_range->second);
  if (f.y_range) gp << fmt::format("set yrange [{}:{}]\n", f.y_range->first, f.y_range->second);
  gp << "plot ";
  int automatic = 0;
  for (std::size_t s = 0; s < f.series.size(); ++s) {
    const Series& series = f.series[s];
    gp << (s ? ", \\\n     " : "") << Quote(dat) << " index " << s << " using "
       << (IsVectors(series.style) ? "1:2:3:4" : "1:2") << " with " << With(series, automatic)
       << " title " << Quote(series.title);
    if (series.color.empty()) ++automatic;
  }
  gp << fmt::format(
      "\nset terminal pngcairo size {},{} noenhanced font 'Helvetica,26' background "
      "rgb 'white'\n",
      2 * f.width_px,
      2 * f.height_px);
  gp << "set output " << Quote(f.name + ".png.part") << "\nreplot\n";
  // Vector PDF for print: the SVG's size in points (1 px = 1 pt), its font.
  gp << fmt::format("set terminal pdfcairo size {}in,{}in noenhanced font 'Helvetica,10'\n",
                    f.width_px / 72.0,
                    f.height_px / 72.0);
  gp << "set output " << Quote(f.name + ".pdf.part") << "\nreplot\n";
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
  for (const char* ext : {".svg", ".png", ".pdf"}) {
    fs::rename(folder / (f.name + ext + std::string(".part")), folder / (f.name + ext));
  }
}

}  // namespace pebbledem::report
