// The figures' series that the run and study pages both draw: force PDFs, rose petals, the
// reference curve (page.h).
#include <algorithm>
#include <array>
#include <functional>

#include <fmt/format.h>

#include "page.h"

namespace pebbledem::report {

bool All(const Row&) {
  return true;
}

Series PdfSeries(const Rows& rows,
                 std::size_t c,
                 const std::function<bool(const Row&)>& keep,
                 std::string title) {
  Series series{std::move(title), {}, {}, Style::kLinesPoints};
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].size() < c + 5 || rows[r][c + 1] == "inf" || !keep(rows[r])) continue;
    series.x.push_back(0.5 * (std::stod(rows[r][c]) + std::stod(rows[r][c + 1])));
    series.y.push_back(std::stod(rows[r][c + 4]));
  }
  return series;
}

Series RosePetal(const Rows& rows,
                 std::size_t c,
                 const std::string& plane,
                 const std::function<bool(const Row&)>& keep,
                 std::string title,
                 double& largest) {
  Series petal{std::move(title), {}, {}, Style::kLines};
  double total = 0.0;
  std::vector<std::array<double, 3>> bins;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].size() < c + 4 || rows[r][c] != plane || !keep(rows[r])) continue;
    const double count = std::stod(rows[r][c + 3]);
    bins.push_back({std::stod(rows[r][c + 1]), std::stod(rows[r][c + 2]), count});
    total += count;
  }
  if (total <= 0.0) return petal;
  // The outline of the bins (no spokes to the centre, so that several diagrams overlay).
  for (const auto& [a0, a1, count] : bins) {
    largest = std::max(largest, count / total);
    petal.x.insert(petal.x.end(), {a0, a1});
    petal.y.insert(petal.y.end(), {count / total, count / total});
  }
  petal.x.push_back(petal.x.front());
  petal.y.push_back(petal.y.front());
  return petal;
}

Figure CurvesFigure(std::string name, std::string title) {
  Figure f;
  f.name = std::move(name);
  f.title = std::move(title);
  f.x_label = "strain (%)";
  f.y_label = "pressure (kPa)";
  return f;
}

Series ReferenceSeries(const study::ReferenceCurve& reference, std::string title) {
  Series ref{std::move(title), {}, {}, Style::kDashed};
  for (int k = 0; k <= 200; ++k) {
    const double x = reference.min_strain_percent +
                     (reference.max_strain_percent - reference.min_strain_percent) * k / 200.0;
    ref.x.push_back(x);
    ref.y.push_back(reference.pressure_kPa(x));
  }
  return ref;
}

void AddRoses(Page& page,
              const fs::path& out,
              const std::string& name_prefix,
              const std::string& title_suffix,
              const std::function<std::vector<Series>(const std::string&, double&)>& petals,
              const std::function<std::string(const std::string&)>& caption) {
  for (const std::string plane : {"XOY", "XOZ", "YOZ"}) {
    Figure rose;
    rose.name = name_prefix + plane;
    rose.title = fmt::format("Contact directions, {} plane{}", plane, title_suffix);
    rose.polar = true;
    double largest = 0.0;
    for (Series& petal : petals(plane, largest)) {
      if (!petal.x.empty()) rose.series.push_back(std::move(petal));
    }
    if (rose.series.empty()) continue;
    rose.y_label = "share of the contacts in each 10-degree sector";
    rose.notes = {fmt::format("largest share {:.3f}", largest)};
    AddFigure(page, rose, out, caption(plane));
  }
}

}  // namespace pebbledem::report
