#include "pebbledem/report/report.h"

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/error.h"
#include "pebbledem/report/figure.h"
#include "pebbledem/study/curve.h"

namespace pebbledem::report {
namespace {

using pebbledem::testing::TempDir;
namespace fs = std::filesystem;

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The texts an SVG shows (legend entries, axis labels, tick labels, notes).
std::set<std::string> Texts(const std::string& svg) {
  std::set<std::string> out;
  const std::string open = "<text>", close = "</text>";
  for (std::size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at + 1)) {
    const std::size_t from = at + open.size(), to = svg.find(close, from);
    if (to == std::string::npos) break;
    std::string t = svg.substr(from, to - from);
    t.erase(0, t.find_first_not_of(' '));  // tick labels come padded
    out.insert(t);
  }
  return out;
}

// How many plotted series an SVG holds (gnuplot's groups gnuplot_plot_1, _2, ...).
int PlotCount(const std::string& svg) {
  std::set<std::string> ids;
  const std::string key = "id=\"gnuplot_plot_";
  for (std::size_t at = svg.find(key); at != std::string::npos; at = svg.find(key, at + 1)) {
    const std::size_t from = at + key.size();
    ids.insert(svg.substr(from, svg.find('"', from) - from));
  }
  return static_cast<int>(ids.size());
}

void Write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

TEST(Figure, DrawsEverySeriesWithItsLegendAxesAndRanges) {
  TempDir dir;
  Figure f;
  f.name = "squares";
  f.title = "Squares";
  f.x_label = "x (mm)";
  f.y_label = "y (mm^2)";
  f.x_range = std::pair{0.0, 10.0};
  Series a{"x squared", {}, {}, Style::kLines}, b{"two x", {}, {}, Style::kPoints};
  for (int k = 0; k <= 10; ++k) {
    a.x.push_back(k);
    a.y.push_back(k * k);
    b.x.push_back(k);
    b.y.push_back(2 * k);
  }
  f.series = {a, b};
  f.notes = {"a note on the plot"};
  Draw(f, dir.path());
  const std::string svg = Read(dir / "squares.svg");
  EXPECT_EQ(PlotCount(svg), 2);
  const auto texts = Texts(svg);
  for (const char* t : {"x squared",
                        "two x",
                        "x (mm)",
                        "y (mm^2)",
                        "Squares",
                        "a note on the plot",
                        "0",
                        "10",
                        "100"}) {
    EXPECT_TRUE(texts.count(t)) << "missing text: " << t;
  }
  EXPECT_GT(fs::file_size(dir / "squares.png"), 1000u);
  // The data behind it, as given.
  const std::string dat = Read(dir / "squares.dat");
  EXPECT_NE(dat.find("# x squared\n0 0\n1 1\n2 4\n"), std::string::npos) << dat;
  EXPECT_FALSE(fs::exists(dir / "squares.svg.part"));
}

TEST(Figure, ABadFigureOrNoGnuplotIsAClearError) {
  TempDir dir;
  Figure empty;
  empty.name = "empty";
  EXPECT_THROW(Draw(empty, dir.path()), Error);
  Figure uneven;
  uneven.name = "uneven";
  uneven.series = {{"s", {1, 2}, {1}, Style::kLines}};
  EXPECT_THROW(Draw(uneven, dir.path()), Error);
  setenv("PEBBLEDEM_GNUPLOT", "/nonexistent/gnuplot", 1);
  Figure ok;
  ok.name = "ok";
  ok.series = {{"s", {1, 2}, {1, 2}, Style::kLines}};
  try {
    Draw(ok, dir.path());
    ADD_FAILURE() << "drew without gnuplot";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot-nox"), std::string::npos) << e.what();
  }
  unsetenv("PEBBLEDEM_GNUPLOT");
}

// A run folder whose curve is the paper's laboratory polynomial itself: the RMSE is 0.
void FakeRun(const fs::path& run) {
  const study::ReferenceCurve lab = study::PaperLaboratoryReference();
  std::string ps = "strain_percent,penetration_mm,pressure_kPa,plate_force_N\n";
  for (int k = 0; k <= 565; ++k) {
    const double x = k / 100.0;
    ps += fmt::format("{},{},{},{}\n", x, x, lab.pressure_kPa(x), 1.0);
  }
  Write(run / "pressure_strain.csv", ps);
  for (const char* s : {"0.00", "3.39", "5.65"}) {
    Write(run / fmt::format("force_pdf_{}.csv", s),
          "f_over_mean_from,f_over_mean_to,count,probability,probability_density\n"
          "0.0,0.5,10,0.4,0.8\n0.5,1.0,10,0.4,0.8\n1.0,inf,5,0.2,0\n");
    std::string d = "plane,angle_from_deg,angle_to_deg,count,force_sum_N\n";
    for (const char* plane : {"XOY", "XOZ", "YOZ"}) {
      for (int b = 0; b < 36; ++b)
        d += fmt::format("{},{},{},{},1\n", plane, 10 * b, 10 * b + 10, 1 + b % 3);
    }
    Write(run / fmt::format("directions_{}.csv", s), d);
  }
  Write(run / "contact_forces.csv",
        "strain_percent,mean_tangential_N,mean_normal_N,mean_resultant_N,share_tangential_sq,"
        "share_normal_sq,contacts\n3.39,1,2,2.2,0.1,0.9,100\n");
}

TEST(Report, ARunGetsItsCurveAgainstTheLaboratoryPdfRosesAndTable2) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  EXPECT_EQ(DetectFolder(run), FolderKind::kRun);
  const ReportSummary summary = WriteReport(run);
  EXPECT_EQ(summary.figures.size(), 5u);  // curve, PDF, three roses
  const std::string ps = Read(run / "figures" / "report" / "pressure_strain.svg");
  EXPECT_EQ(PlotCount(ps), 2);
  const auto texts = Texts(ps);
  EXPECT_TRUE(texts.count("laboratory (paper, Table 1)"));
  EXPECT_TRUE(texts.count("RMSE against the laboratory curve: 0.00 kPa"));
  EXPECT_TRUE(texts.count("strain (%)"));
  EXPECT_TRUE(texts.count("pressure (kPa)"));
  // The PDF: one series per checkpoint written, the open last bin left out.
  const std::string pdf = Read(run / "figures" / "report" / "force_pdf.svg");
  EXPECT_EQ(PlotCount(pdf), 3);
  const std::string dat = Read(run / "figures" / "report" / "force_pdf.dat");
  EXPECT_NE(dat.find("0.25 0.8\n0.75 0.8\n\n"), std::string::npos) << dat;
  EXPECT_EQ(PlotCount(Read(run / "figures" / "report" / "rose_XOZ.svg")), 2);  // 3.39, 5.65
  const std::string html = Read(summary.html);
  EXPECT_EQ(std::count_if(summary.figures.begin(),
                          summary.figures.end(),
                          [](const fs::path& p) { return fs::exists(p); }),
            5);
  std::size_t svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos;
       at = html.find("<svg", at + 1)) {
    ++svgs;
  }
  EXPECT_EQ(svgs, 5u);
  EXPECT_NE(html.find("the paper's Table 2"), std::string::npos);
  EXPECT_EQ(html.find("http"), html.find("http://www.w3.org"));  // nothing fetched but XML names
}

TEST(Report, AStudyGetsItsRmseAgainstFrictionAndALibraryItsCountCurves) {
  TempDir dir;
  Write(dir / "cal" / "calibration.csv",
        "friction,seed,rmse_kPa,peak_kPa,run,stage,status\n0.3,1,9,5,a,sweep,done\n"
        "0.3,2,11,5,b,sweep,done\n0.5,1,4,5,c,sweep,done\n0.5,2,6,5,d,sweep,done\n");
  const ReportSummary study = WriteReport(dir / "cal");
  EXPECT_EQ(study.kind, FolderKind::kStudy);
  ASSERT_EQ(study.figures.size(), 1u);
  const std::string svg = Read(study.figures[0]);
  EXPECT_EQ(PlotCount(svg), 2);
  EXPECT_TRUE(Texts(svg).count("mean over seeds"));
  EXPECT_NE(
      Read(dir / "cal" / "figures" / "report" / "calibration_rmse.dat").find("0.3 10\n0.5 5\n"),
      std::string::npos);

  Write(dir / "lib" / "library.json", R"({"format_version": 1, "clumps": []})");
  Write(
      dir / "lib" / "count_table.csv",
      "id,builder,spheres,volume_mm3,volume_error_vs_visual_hull,volume_error_vs_scaled_sections,"
      "iou_front,iou_left,iou_top\na,three-view,5,1,0,-0.2,1,1,1\na,three-view,10,1,0,-0.1,1,1,1\n"
      "b,three-view,5,1,0,-0.3,1,1,1\nb,three-view,10,1,0,-0.05,1,1,1\n");
  const ReportSummary lib = WriteReport(dir / "lib");
  EXPECT_EQ(lib.kind, FolderKind::kLibrary);
  ASSERT_EQ(lib.figures.size(), 1u);
  const std::string counts = Read(lib.figures[0]);
  EXPECT_EQ(PlotCount(counts), 2);
  EXPECT_TRUE(Texts(counts).count("a"));
  EXPECT_TRUE(Texts(counts).count("spheres per clump"));
}

TEST(Report, AFolderOfNothingKnownIsNamed) {
  TempDir dir;
  try {
    DetectFolder(dir.path());
    FAIL() << "an empty folder was taken for a report";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.path().string()), std::string::npos);
  }
}

}  // namespace
}  // namespace pebbledem::report
