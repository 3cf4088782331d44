// A clump library's page: its clumps' figures, QA images and tables, and the 3D viewer.
#include <algorithm>
#include <map>

#include <fmt/format.h>

#include "page.h"
#include "pebbledem/core/csv.h"
#include "viewer_script.h"

namespace pebbledem::report {

namespace {

// The interactive 3D viewer of the library's clumps: each clump's glTF file inline as base64,
// the viewer's script inline after it. The page's meshes (meshes/preview/<id>.glb, decimated by
// `process` and `import`) where the library has them, else the full ones (meshes/<id>.glb).
void ViewerSection(const fs::path& dir, Page& page) {
  const fs::path full = dir / "meshes";
  std::vector<fs::path> files;
  bool preview = false;
  if (fs::is_directory(full)) {
    for (const auto& e : fs::directory_iterator(full)) {
      if (e.path().extension() != ".glb" || e.path().stem() == "library") continue;
      const fs::path small = full / "preview" / e.path().filename();
      preview = fs::is_regular_file(small);
      files.push_back(preview ? small : e.path());
    }
  }
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return a.filename() < b.filename();
  });
  if (files.empty()) return;
  std::string html =
      "<section id=\"viewer-section\"><h2>The clumps in 3D</h2>\n"
      "<div id=\"viewer\" data-state=\"loading\"><label>clump <select></select></label> "
      "<span class=\"viewer-info\"></span><canvas></canvas></div>\n";
  html += preview ? "<p class=\"note\">Each clump's union-of-spheres surface, decimated for "
                    "this page (meshes/preview/&lt;id&gt;.glb; the full mesh is "
                    "meshes/&lt;id&gt;.glb) (drag to turn, scroll to zoom, right-drag to "
                    "pan).</p>\n"
                  : "<p class=\"note\">Each clump's union-of-spheres surface from "
                    "meshes/&lt;id&gt;.glb (drag to turn, scroll to zoom, right-drag to "
                    "pan).</p>\n";
#ifdef PEBBLEDEM_HAS_VIEWER
  html += "<script type=\"application/json\" id=\"viewer-meshes\">{";
  for (std::size_t i = 0; i < files.size(); ++i) {
    html += fmt::format("{}\"{}\": \"{}\"",
                        i ? ",\n" : "",
                        Escape(files[i].stem().string()),
                        Base64(ReadTextFile(files[i])));
  }
  html += "}</script>\n<script>";
  // A script's text ends at the first "</script"; the bundle holds none, but be sure.
  std::string script = ViewerScript();
  for (std::size_t at = script.find("</script"); at != std::string::npos;
       at = script.find("</script", at)) {
    script.replace(at, 2, "<\\/");
  }
  html += script + "</script>\n";
#else
  html +=
      "<p class=\"note\">This pebbledem was built without the 3D viewer (npm was not found "
      "at build time): open the meshes in any glTF viewer.</p>\n";
#endif
  page.sections.push_back(html + "</section>\n");
}

}  // namespace

void LibraryFigures(const fs::path& dir, const fs::path& out, Page& page) {
  const fs::path table = dir / "count_table.csv";
  if (fs::is_regular_file(table)) {
    const auto rows = ReadCsvCells(table);
    std::map<std::string, Series> by_clump;
    for (std::size_t r = 1; r < rows.size(); ++r) {
      if (rows[r].size() < 6) continue;
      Series& s = by_clump[rows[r][0]];
      s.title = rows[r][0];
      s.style = Style::kLinesPoints;
      s.x.push_back(std::stod(rows[r][2]));
      s.y.push_back(100.0 * std::stod(rows[r][5]));
    }
    Figure f;
    f.name = "count_error";
    f.title = "Sphere count against volume error";
    f.x_label = "spheres per clump";
    f.y_label = "volume error against the scaled-section solid (%)";
    for (auto& [id, s] : by_clump) f.series.push_back(std::move(s));
    if (!f.series.empty()) {
      AddFigure(
          page, f, out, "Each clump's volume error against its sphere count (count_table.csv).");
    }
  }
  ViewerSection(dir, page);
  // Each clump's picture (its spheres' projections over the detected silhouettes) beside its
  // three photographs with the detected contours drawn (the vision stage's QA thumbnails).
  const fs::path pictures = dir / "figures";
  if (fs::is_directory(pictures)) {
    std::vector<fs::path> svgs;
    for (const auto& e : fs::directory_iterator(pictures)) {
      if (e.path().extension() == ".svg") svgs.push_back(e.path());
    }
    std::sort(svgs.begin(), svgs.end());
    for (const fs::path& svg : svgs) {
      const std::string id = svg.stem().string();
      std::string photos;
      for (const char* view : {"front", "left", "top"}) {
        const fs::path jpg = dir / "contours" / id / fmt::format("{}_qa_small.jpg", view);
        if (!fs::is_regular_file(jpg)) continue;
        photos += fmt::format(
            "<img class=\"qa\" alt=\"{} {} photograph with its contour\" "
            "src=\"data:image/jpeg;base64,{}\">",
            Escape(id),
            view,
            Base64(ReadTextFile(jpg)));
      }
      page.sections.push_back(fmt::format(
          "<figure class=\"clump\" id=\"clump-{}\">{}<div class=\"photos\">{}</div>"
          "<figcaption>{}: the clump's projections over the three views' detected silhouettes; "
          "{}</figcaption></figure>\n",
          Escape(id),
          InlineSvg(svg),
          photos,
          Escape(id),
          photos.empty() ? "no photographs in contours/ beside the library"
                         : "the front, left and top photographs with the detected outline "
                           "(green), upper and lower curves and chord"));
    }
  }
  page.sections.push_back(HtmlTable(dir / "clumps.csv", "Clumps"));
  page.sections.push_back(HtmlTable(dir / "validation.csv", "Validation"));
  page.sections.push_back(HtmlTable(dir / "validation_thresholds.csv", "Validation thresholds"));
}

}  // namespace pebbledem::report
