// The report page and its HTML parts: text escaped, tables, inline SVG and base64, a figure
// drawn and placed, the page's HTML (page.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "page.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/csv.h"
#include "pebbledem/core/error.h"

namespace pebbledem::report {

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::size_t ColumnIndex(const Rows& rows, const std::string& name, const fs::path& file) {
  if (rows.empty()) throw Error::BadFile(file.string(), "is empty: expected a header row");
  const auto at = std::find(rows.front().begin(), rows.front().end(), name);
  if (at == rows.front().end()) throw Error::BadField(file.string(), name, "no such column");
  return static_cast<std::size_t>(at - rows.front().begin());
}

std::vector<double> NumberColumn(const Rows& rows, const std::string& name, const fs::path& file) {
  const std::size_t c = ColumnIndex(rows, name, file);
  std::vector<double> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    double v = std::nan("");
    if (c < rows[r].size() && !rows[r][c].empty()) {
      char* end = nullptr;
      const double parsed = std::strtod(rows[r][c].c_str(), &end);
      if (end != rows[r][c].c_str() && *end == '\0') v = parsed;
    }
    out.push_back(v);
  }
  return out;
}

std::string HtmlTable(const fs::path& file, const std::string& caption) {
  if (!fs::is_regular_file(file)) return "";
  const auto rows = ReadCsvCells(file);
  if (rows.empty()) return "";
  std::string html = "<div class=\"table\"><table><caption>" + Escape(caption) + " <small>(" +
                     Escape(file.filename().string()) + ")</small></caption>\n<tr>";
  for (const std::string& h : rows.front()) html += "<th>" + Escape(h) + "</th>";
  html += "</tr>\n";
  for (std::size_t r = 1; r < rows.size(); ++r) {
    html += "<tr>";
    for (const std::string& c : rows[r]) html += "<td>" + Escape(c) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table></div>\n";
}

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (std::size_t k = 0; k < 4; ++k) {
      out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63u] : '=';
    }
  }
  return out;
}

std::string InlineSvg(const fs::path& svg) {
  std::string text = ReadTextFile(svg);
  const std::size_t start = text.find("<svg");
  return start == std::string::npos ? "" : text.substr(start);
}

void AddFigure(Page& page, Figure f, const fs::path& folder, const std::string& caption) {
  f.show_title = f.show_title && page.figure_titles;
  Draw(f, folder);
  const fs::path svg = folder / (f.name + ".svg");
  page.figures.push_back(svg);
  page.sections.push_back(
      fmt::format("<figure id=\"{}\">{}<figcaption>{} <small>({}.svg, {}.png, "
                  "{}.pdf)</small></figcaption></figure>\n",
                  f.name,
                  InlineSvg(svg),
                  Escape(caption),
                  f.name,
                  f.name,
                  f.name));
}

std::string Html(const Page& page) {
  std::string html = fmt::format(R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{}</title>
<style>
body {{ font-family: Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }}
figure {{ display: inline-block; margin: 1em; vertical-align: top; }}
figure svg {{ max-width: 100%; height: auto; }}
figure.clump {{ display: block; border-top: 1px solid #ddd; padding-top: 0.5em; }}
figure.clump svg {{ max-width: 520px; vertical-align: top; }}
.photos {{ display: inline-block; vertical-align: top; }}
#viewer canvas {{ display: block; width: 100%; height: 460px; border: 1px solid #ccc; margin-top: 0.4em; }}
.viewer-info, .note {{ color: #555; font-size: 0.9em; }}
img.qa {{ width: 240px; margin: 0 0.3em 0.3em 0; }}
table {{ border-collapse: collapse; margin: 1.5em 0; font-size: 0.85em; }}
caption {{ text-align: left; font-weight: bold; margin-bottom: 0.4em; }}
td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: right; white-space: nowrap; }}
div.table {{ overflow-x: auto; max-width: 100%; }}
</style></head><body>
<h1>{}</h1>
)",
                                 Escape(page.title),
                                 Escape(page.title));
  for (const std::string& s : page.sections) html += s;
  return html + "</body></html>\n";
}

}  // namespace pebbledem::report
