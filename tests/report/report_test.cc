#include "pebbledem/report/report.h"

#include <cmath>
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

using pebbledem::testing::ReadFile;
using pebbledem::testing::TempDir;
using pebbledem::testing::WriteFile;
namespace fs = std::filesystem;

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
  const std::string svg = ReadFile(dir / "squares.svg");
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
  const std::string dat = ReadFile(dir / "squares.dat");
  EXPECT_NE(dat.find("# x squared\n0 0\n1 1\n2 4\n"), std::string::npos) << dat;
  EXPECT_FALSE(fs::exists(dir / "squares.svg.part"));
}

// Figures to print: twelve series that name no colour look alike in no pair (the Okabe-Ito
// palette's eight, then with a dash pattern), the legend stands below the data, and a vector
// PDF is written beside the SVG and PNG.
TEST(Figure, ManySeriesNeverShareALookAndAVectorPdfIsWritten) {
  TempDir dir;
  Figure f;
  f.name = "many";
  f.title = "Twelve clumps";
  f.x_label = "x (mm)";
  f.y_label = "y (mm)";
  for (int k = 0; k < 12; ++k) {
    f.series.push_back(
        {fmt::format("clump {}", k), {0.0, 1.0}, {1.0 * k, 1.0 * k + 1}, Style::kLines});
  }
  Draw(f, dir.path());
  const std::string gp = ReadFile(dir / "many.gp");
  std::set<std::string> looks;
  for (std::size_t at = gp.find(" with "); at != std::string::npos;
       at = gp.find(" with ", at + 1)) {
    looks.insert(gp.substr(at, gp.find(" title ", at) - at));
  }
  EXPECT_EQ(looks.size(), 12u) << gp;
  EXPECT_NE(gp.find("lc rgb '#0072B2'"), std::string::npos) << gp;  // the palette's first
  EXPECT_NE(gp.find("set key below"), std::string::npos) << gp;
  EXPECT_EQ(ReadFile(dir / "many.pdf").substr(0, 5), "%PDF-");
  EXPECT_FALSE(fs::exists(dir / "many.pdf.part"));
}

// Values spanning decades on a log axis (its ticks 1, 10, 100, 1000); a figure for a paper drawn
// without its title, its notes kept.
TEST(Figure, ALogAxisAndAFigureWithoutItsTitle) {
  TempDir dir;
  Figure f;
  f.name = "decades";
  f.title = "A title for the page";
  f.x_label = "friction (-)";
  f.y_label = "RMSE (kPa)";
  f.log_y = true;
  f.show_title = false;
  f.notes = {"a note kept"};
  f.series = {{"runs", {0.1, 0.2, 0.3, 0.4}, {1.5, 20.0, 300.0, 1361.0}, Style::kPoints}};
  Draw(f, dir.path());
  EXPECT_NE(ReadFile(dir / "decades.gp").find("set logscale y"), std::string::npos);
  const auto texts = Texts(ReadFile(dir / "decades.svg"));
  for (const char* t : {"1", "10", "100", "1000", "a note kept"}) {
    EXPECT_TRUE(texts.count(t)) << "missing text: " << t;
  }
  EXPECT_FALSE(texts.count("A title for the page"));
}

// A rose diagram's angles labelled every 30 degrees round its rim, a radial scale, and what the
// radius is.
TEST(Figure, ARoseHasAngleLabelsARadialScaleAndItsRadiusNamed) {
  TempDir dir;
  Figure f;
  f.name = "rose";
  f.title = "Contact directions";
  f.polar = true;
  f.y_label = "share of the contacts";
  Series petal{"petal", {}, {}, Style::kLines};
  for (int a = 0; a <= 360; a += 10) {
    petal.x.push_back(a);
    petal.y.push_back(0.02 + 0.01 * std::cos(a * 3.14159265 / 90.0));
  }
  f.series = {petal};
  Draw(f, dir.path());
  const auto texts = Texts(ReadFile(dir / "rose.svg"));
  for (int a = 0; a < 360; a += 30) {
    EXPECT_TRUE(texts.count(std::to_string(a))) << "missing angle label " << a;
  }
  EXPECT_TRUE(texts.count("0.01")) << "missing the radial scale";
  EXPECT_TRUE(texts.count("radius: share of the contacts"));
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

TEST(Figure, SegmentsAndArrowsCarryTheirEndsWidthsAndColours) {
  TempDir dir;
  Figure f;
  f.name = "segments";
  f.equal_axes = true;
  f.notes = {"a note above"};
  Series thin{"thin", {0, 1}, {0, 0}, Style::kSegments};
  thin.dx = {1, 1};
  thin.dy = {2, -2};
  thin.line_width = 0.5;
  thin.color = "#123456";
  Series arrows{"arrows", {5}, {5}, Style::kArrows};
  arrows.dx = {-1};
  arrows.dy = {0};
  f.series = {thin, arrows};
  Draw(f, dir.path());
  EXPECT_NE(ReadFile(dir / "segments.dat").find("0 0 1 2\n1 0 1 -2\n\n\n# arrows\n5 5 -1 0\n"),
            std::string::npos)
      << ReadFile(dir / "segments.dat");
  const std::string gp = ReadFile(dir / "segments.gp");
  EXPECT_NE(gp.find("using 1:2:3:4 with vectors nohead lw 0.5 lc rgb '#123456'"), std::string::npos)
      << gp;
  EXPECT_NE(gp.find("set size ratio -1"), std::string::npos);
  const std::string svg = ReadFile(dir / "segments.svg");
  EXPECT_EQ(PlotCount(svg), 2);
  EXPECT_TRUE(Texts(svg).count("a note above"));                 // in the title, out of the picture
  EXPECT_NE(svg.find("rgb( 18,  52,  86)"), std::string::npos);  // #123456
  Series bad{"bad", {0, 1}, {0, 0}, Style::kSegments};
  bad.dx = {1};
  bad.dy = {1, 1};
  f.series = {bad};
  EXPECT_THROW(Draw(f, dir.path()), Error);
}

// Gnuplot runs what stands between backquotes inside double-quoted strings: a folder or a title
// that holds one must reach the script as text (issue: command injection through the report).
TEST(Figure, BackquotesAndQuotesInNamesAndTitlesAreDrawnNotRun) {
  TempDir dir;
  struct InFolder {  // where a command in a folder's name would run; back out however it ends
    fs::path back = fs::current_path();
    explicit InFolder(const fs::path& p) { fs::current_path(p); }
    ~InFolder() { fs::current_path(back); }
  } in_dir(dir.path());
  const fs::path folder = dir / "figs`touch pwned_by_folder`";
  const fs::path by_title = dir / "pwned_by_title";
  Figure f;
  f.name = "quoted";
  f.title = "it's `touch " + by_title.string() + "`";
  f.x_label = "x \\n \"x\"";
  f.notes = {"first line\nsecond's line"};
  f.series = {Series{"q's $HOME", {0, 1}, {0, 1}, Style::kLines}};
  Draw(f, folder);
  EXPECT_FALSE(fs::exists(dir / "pwned_by_folder"));
  EXPECT_FALSE(fs::exists(by_title));
  const auto texts = Texts(ReadFile(folder / "quoted.svg"));
  for (const std::string& t : {f.title,
                               f.x_label,
                               std::string("first line"),
                               std::string("second's line"),
                               f.series[0].title}) {
    EXPECT_TRUE(texts.count(t)) << t;
  }
}

// A run folder whose curve is the paper's laboratory polynomial itself: the RMSE is 0.
void FakeRun(const fs::path& run) {
  const study::ReferenceCurve lab = study::PaperLaboratoryReference();
  std::string ps = "strain_percent,penetration_mm,pressure_kPa,plate_force_N\n";
  for (int k = 0; k <= 565; ++k) {
    const double x = k / 100.0;
    ps += fmt::format("{},{},{},{}\n", x, x, lab.pressure_kPa(x), 1.0);
  }
  WriteFile(run / "pressure_strain.csv", ps);
  for (const char* s : {"0.00", "3.39", "5.65"}) {
    WriteFile(run / fmt::format("force_pdf_{}.csv", s),
              "f_over_mean_from,f_over_mean_to,count,probability,probability_density\n"
              "0.0,0.5,10,0.4,0.8\n0.5,1.0,10,0.4,0.8\n1.0,inf,5,0.2,0\n");
    std::string d = "plane,angle_from_deg,angle_to_deg,count,force_sum_N\n";
    for (const char* plane : {"XOY", "XOZ", "YOZ"}) {
      for (int b = 0; b < 36; ++b)
        d += fmt::format("{},{},{},{},1\n", plane, 10 * b, 10 * b + 10, 1 + b % 3);
    }
    WriteFile(run / fmt::format("directions_{}.csv", s), d);
  }
  // Force chains at 3.39 %: three chains of 1, 2 and 6 N (mean 3 N), so one in each of the
  // classes below 0.5, 0.5-1 and above 2 mean forces. Velocities: two clumps 50 mm apart along
  // x, so the longest arrow is 5 mm, for the faster (2 mm/s, downwards).
  WriteFile(
      run / "vtk" / "force_chains_3.39.vtp",
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\">\n<PolyData>\n<Piece "
      "NumberOfPoints=\"3\" NumberOfVerts=\"0\" NumberOfLines=\"3\">\n<CellData>\n"
      "<DataArray type=\"Float64\" Name=\"force_N\" format=\"ascii\">\n1\n2\n6\n</DataArray>\n"
      "</CellData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" "
      "format=\"ascii\">\n0.01 0 0.02\n0.03 0 0.02\n0.02 0.5 0.04\n</DataArray>\n</Points>\n"
      "<Lines>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n0 1\n1 2\n"
      "2 0\n</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n");
  WriteFile(run / "vtk" / "velocity_3.39.vtp",
            "<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"2\"><PointData>\n"
            "<DataArray type=\"Float64\" Name=\"velocity_m_s\" NumberOfComponents=\"3\" "
            "format=\"ascii\">\n0 7 -0.002\n0.001 0 0\n</DataArray></PointData><Points>"
            "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
            "0.05 0 0.01\n0.1 0 0.01\n</DataArray></Points></Piece></PolyData></VTKFile>\n");
  WriteFile(run / "contact_forces.csv",
            "strain_percent,mean_tangential_N,mean_normal_N,mean_resultant_N,share_tangential_sq,"
            "share_normal_sq,contacts\n3.39,1,2,2.2,0.1,0.9,100\n");
}

TEST(Report, ARunGetsItsCurveAgainstTheLaboratoryPdfRosesAndTable2) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  EXPECT_EQ(DetectFolder(run), FolderKind::kRun);
  const ReportSummary summary = WriteReport(run);
  EXPECT_EQ(summary.figures.size(), 7u);  // curve, PDF, three roses, chains, velocities
  const std::string ps = ReadFile(run / "figures" / "report" / "pressure_strain.svg");
  EXPECT_EQ(PlotCount(ps), 2);
  const auto texts = Texts(ps);
  EXPECT_TRUE(texts.count("laboratory (paper, Table 1)"));
  EXPECT_TRUE(texts.count("RMSE against the laboratory curve: 0.00 kPa"));
  EXPECT_TRUE(texts.count("strain (%)"));
  EXPECT_TRUE(texts.count("pressure (kPa)"));
  // The PDF: one series per checkpoint written, the open last bin left out.
  const std::string pdf = ReadFile(run / "figures" / "report" / "force_pdf.svg");
  EXPECT_EQ(PlotCount(pdf), 3);
  // The PDF is of the resultant contact forces' magnitudes, and its axis says so.
  EXPECT_TRUE(Texts(pdf).count("contact force / mean contact force (-)"));
  const std::string dat = ReadFile(run / "figures" / "report" / "force_pdf.dat");
  EXPECT_NE(dat.find("0.25 0.8\n0.75 0.8\n\n"), std::string::npos) << dat;
  EXPECT_EQ(PlotCount(ReadFile(run / "figures" / "report" / "rose_XOZ.svg")), 2);  // 3.39, 5.65
  const std::string html = ReadFile(summary.html);
  EXPECT_EQ(std::count_if(summary.figures.begin(),
                          summary.figures.end(),
                          [](const fs::path& p) { return fs::exists(p); }),
            7);
  std::size_t svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos;
       at = html.find("<svg", at + 1)) {
    ++svgs;
  }
  EXPECT_EQ(svgs, 7u);

  // The bed at 3.39 %: each chain in its class, in mm, projected onto XOZ (y dropped).
  const fs::path figures = run / "figures" / "report";
  const std::string chains = ReadFile(figures / "force_chains_3.39.svg");
  EXPECT_EQ(PlotCount(chains), 3);
  const auto chain_texts = Texts(chains);
  for (const char* t : {"F &lt; 0.5 mean", "0.5-1 mean", "F > 2 mean", "x (mm)", "z (mm)"}) {
    EXPECT_TRUE(chain_texts.count(t)) << t;
  }
  EXPECT_FALSE(chain_texts.count("1-2 mean"));
  EXPECT_TRUE(chain_texts.count("3 chains, mean 3 N, largest 6 N"));
  EXPECT_EQ(ReadFile(figures / "force_chains_3.39.dat"),
            "# F < 0.5 mean\n10 20 20 0\n\n\n# 0.5-1 mean\n30 20 -10 20\n\n\n"
            "# F > 2 mean\n20 40 -10 -20\n\n\n");
  const std::string arrows = ReadFile(figures / "velocity_3.39.dat");
  EXPECT_NE(arrows.find("# velocity in XOZ\n50 10 0 -5\n100 10 2.5 0\n"), std::string::npos)
      << arrows;
  EXPECT_TRUE(Texts(ReadFile(figures / "velocity_3.39.svg"))
                  .count("2 clumps; the longest arrow (5 mm) is 2 mm/s"));
  // A binary array is named, with its file.
  WriteFile(run / "vtk" / "velocity_4.52.vtp",
            "<DataArray type=\"Float64\" Name=\"velocity_m_s\" format=\"binary\">AAAA</DataArray>");
  try {
    WriteReport(run);
    ADD_FAILURE() << "a binary VTK array was read";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("velocity_4.52.vtp"), std::string::npos) << what;
    EXPECT_NE(what.find("velocity_m_s"), std::string::npos) << what;
  }
  EXPECT_NE(html.find("the paper's Table 2"), std::string::npos);
  EXPECT_EQ(html.find("http"), html.find("http://www.w3.org"));  // nothing fetched but XML names
}

// The verdict first on a run's page, from metadata.json: valid or why not, the warnings, the
// figures it turns on; text from the file escaped; a run without metadata.json (not finished)
// says so, and a damaged one is an error naming it.
TEST(Report, ARunsPageOpensWithItsVerdict) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  std::string html = ReadFile(WriteReport(run).html);
  EXPECT_NE(html.find("Verdict: none yet"), std::string::npos);
  WriteFile(run / "metadata.json",
            R"({"validity": {"valid": false, "reasons": ["8 pebbles <b>touched</b> the plate"]},
               "warnings": ["the layer is thin & the plate narrow"],
               "notes": {"plate_pebbles": 8, "spheres": 22081, "porosity_bulk": 0.48003,
                         "target_porosity": 0.48,
                         "making_friction": 0.2368, "quasi_static": true}})");
  html = ReadFile(WriteReport(run).html);
  const std::size_t verdict = html.find("<h2>Verdict: NOT VALID</h2>");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("<figure"));  // before the curve
  EXPECT_NE(html.find("<li>8 pebbles &lt;b&gt;touched&lt;/b&gt; the plate</li>"),
            std::string::npos);
  EXPECT_NE(html.find("<li>the layer is thin &amp; the plate narrow</li>"), std::string::npos);
  EXPECT_NE(html.find("<th>bulk porosity (pebbles' volume / container area x layer)</th><td>0.48"
                      "</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<td>0.2368</td>"), std::string::npos);
  EXPECT_NE(html.find("<th>pebbles on the plate at the validity strain</th><td>8</td>"),
            std::string::npos);
  EXPECT_NE(html.find("<th>spheres</th><td>22081</td>"), std::string::npos);  // not 2.208e+04
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  WriteFile(run / "metadata.json", R"({"notes": {"clumps": 12}})");  // the LIGGGHTS engine's
  EXPECT_NE(ReadFile(WriteReport(run).html).find("<h2>Verdict: not judged"), std::string::npos);
  WriteFile(run / "metadata.json", R"({"validity": {"valid": true}})");
  EXPECT_NE(ReadFile(WriteReport(run).html).find("<h2>Verdict: valid</h2>"), std::string::npos);
  for (const char* damaged : {"{\"validity\": ", "{\"validity\": {\"valid\": \"yes\"}}"}) {
    WriteFile(run / "metadata.json", damaged);
    const std::string message = pebbledem::testing::ErrorOf([&] { WriteReport(run); });
    EXPECT_NE(message.find("metadata.json"), std::string::npos) << message;
  }
}

// A run pressed with other compression.checkpoints_percent (0.5, 1 and 2 %) gets its figures:
// the report takes the checkpoints from the run's files (it held the paper's six strains as
// text, and such a run's PDFs, roses and force chains were silently left out).
// `pebbledem report --no-titles`: the figures for a paper, without their titles; the axes, the
// legend and the notes stay, and the page keeps its captions.
TEST(Report, FiguresWithoutTitlesKeepTheirAxesLegendAndCaptions) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  ReportOptions options;
  options.figure_titles = false;
  const ReportSummary summary = WriteReport(run, options);
  const auto texts = Texts(ReadFile(run / "figures" / "report" / "pressure_strain.svg"));
  EXPECT_FALSE(texts.count("Pressure-strain curve"));
  for (const char* t : {"strain (%)",
                        "laboratory (paper, Table 1)",
                        "RMSE against the laboratory curve: 0.00 kPa"}) {
    EXPECT_TRUE(texts.count(t)) << "missing text: " << t;
  }
  EXPECT_NE(ReadFile(summary.html).find("Pressure on the plate against strain"), std::string::npos);
}

TEST(Report, ARunWithOtherCheckpointsGetsItsFigures) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  for (const auto& [from, to] : {std::pair{"0.00", "0.50"}, {"3.39", "1.00"}, {"5.65", "2.00"}}) {
    for (const char* kind : {"force_pdf", "directions"}) {
      fs::rename(run / fmt::format("{}_{}.csv", kind, from),
                 run / fmt::format("{}_{}.csv", kind, to));
    }
  }
  fs::rename(run / "vtk" / "force_chains_3.39.vtp", run / "vtk" / "force_chains_1.00.vtp");
  fs::rename(run / "vtk" / "velocity_3.39.vtp", run / "vtk" / "velocity_1.00.vtp");
  // Not checkpoints: names of another form are left alone, never drawn.
  WriteFile(run / "force_pdf_<b>.csv", "x\n");
  WriteFile(run / "directions_1.csv", "x\n");
  const ReportSummary summary = WriteReport(run);
  const fs::path figures = run / "figures" / "report";
  EXPECT_EQ(summary.figures.size(), 7u);  // curve, PDF, three roses, chains, velocities
  const auto pdf_texts = Texts(ReadFile(figures / "force_pdf.svg"));
  EXPECT_EQ(PlotCount(ReadFile(figures / "force_pdf.svg")), 3);
  for (const char* t : {"strain 0.50 %", "strain 1.00 %", "strain 2.00 %"}) {
    EXPECT_TRUE(pdf_texts.count(t)) << t;
  }
  // The roses of the second half: 1 and 2 % (at or past half of 2 %), not 0.5 %.
  EXPECT_EQ(PlotCount(ReadFile(figures / "rose_XOZ.svg")), 2);
  EXPECT_TRUE(fs::exists(figures / "force_chains_1.00.svg"));
  EXPECT_TRUE(fs::exists(figures / "velocity_1.00.svg"));
  const std::string html = ReadFile(summary.html);
  EXPECT_NE(html.find("Force chains at strain 1.00 %"), std::string::npos);
  EXPECT_EQ(html.find("&lt;b&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
}

// A run's VTK files as the solver now writes them, numbered by checkpoint with a ParaView
// collection giving each its strain: the page finds the 3.39 % force chains and velocities
// through the collections (the fake run's three checkpoints are files 0, 1 and 2); a collection
// naming a file outside vtk/ is refused, naming the collection.
TEST(Report, ARunsVtkFilesAreFoundThroughItsCollections) {
  TempDir dir;
  const fs::path run = dir / "run";
  FakeRun(run);
  fs::rename(run / "vtk" / "force_chains_3.39.vtp", run / "vtk" / "force_chains_001.vtp");
  fs::rename(run / "vtk" / "velocity_3.39.vtp", run / "vtk" / "velocity_001.vtp");
  for (const char* series : {"force_chains", "velocity"}) {
    WriteFile(run / "vtk" / fmt::format("{}.pvd", series),
              fmt::format("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\">\n<Collection>\n"
                          "<DataSet timestep=\"0\" part=\"0\" file=\"{0}_000.vtp\"/>\n"
                          "<DataSet timestep=\"3.39\" part=\"0\" file=\"{0}_001.vtp\"/>\n"
                          "<DataSet timestep=\"5.65\" part=\"0\" file=\"{0}_002.vtp\"/>\n"
                          "</Collection>\n</VTKFile>\n",
                          series));
  }
  const ReportSummary summary = WriteReport(run);
  EXPECT_EQ(summary.figures.size(), 7u);  // curve, PDF, three roses, chains, velocities
  EXPECT_TRUE(fs::exists(run / "figures" / "report" / "force_chains_3.39.svg"));
  EXPECT_TRUE(fs::exists(run / "figures" / "report" / "velocity_3.39.svg"));
  EXPECT_NE(ReadFile(summary.html).find("vtk/force_chains_001.vtp in ParaView"), std::string::npos);
  WriteFile(run / "vtk" / "velocity.pvd",
            "<Collection><DataSet timestep=\"3.39\" part=\"0\" file=\"../../x.vtp\"/>"
            "</Collection>");
  const std::string what = pebbledem::testing::ErrorOf([&] { WriteReport(run); });
  EXPECT_NE(what.find("velocity.pvd"), std::string::npos) << what;
  EXPECT_NE(what.find("a relative path inside its folder"), std::string::npos) << what;
}

TEST(Report, AStudyGetsItsRmseAgainstFrictionAndALibraryItsCountCurves) {
  TempDir dir;
  WriteFile(dir / "cal" / "calibration.csv",
            "friction,seed,rmse_kPa,peak_kPa,run,stage,status\n0.3,1,9,5,runs/a,sweep,finished\n"
            "0.3,2,11,5,runs/b,sweep,finished\n0.5,1,4,5,runs/c,sweep,finished\n"
            "0.5,2,6,5,runs/d,sweep,failed\n");
  WriteFile(dir / "cal" / "calibration.json",
            R"({"key": "material.friction", "reference": {"name": "paper-laboratory"}})");
  for (const char* run : {"a", "c", "d"}) {  // b's folder is gone, d failed: two curves
    WriteFile(dir / "cal" / "runs" / run / "pressure_strain.csv",
              "strain_percent,penetration_mm,pressure_kPa,plate_force_N\n0,0,0,0\n5,3,20,1\n");
  }
  const ReportSummary study = WriteReport(dir / "cal");
  EXPECT_EQ(study.kind, FolderKind::kStudy);
  ASSERT_EQ(study.figures.size(), 2u);  // RMSE against friction, the curves
  const std::string curves = ReadFile(study.figures[1]);
  EXPECT_EQ(PlotCount(curves), 3);
  for (const char* t : {"friction 0.3 (seed 1)",
                        "friction 0.5 (seed 1)",
                        "laboratory (paper, Table 1)",
                        "strain (%)",
                        "pressure (kPa)"}) {
    EXPECT_TRUE(Texts(curves).count(t)) << t;
  }
  const std::string svg = ReadFile(study.figures[0]);
  EXPECT_EQ(PlotCount(svg), 2);
  EXPECT_TRUE(Texts(svg).count("mean over seeds"));
  EXPECT_NE(
      ReadFile(dir / "cal" / "figures" / "report" / "calibration_rmse.dat").find("0.3 10\n0.5 5\n"),
      std::string::npos);

  // A size study: its peaks beside the paper's, every curve, and the PDFs and roses at its last
  // strain only (5.65 %, not 3.39 %), one series per run.
  WriteFile(dir / "size" / "study.csv",
            "specimen.size_ratio,seed,peak_kPa,final_kPa,run,status\n1.1,7,30,20,runs/x,finished\n"
            "1.5,7,4,3,runs/y,finished\n");
  WriteFile(dir / "size" / "study_curves.csv",
            "specimen.size_ratio,seed,strain_percent,pressure_kPa\n1.1,7,0,0\n1.1,7,5.65,30\n"
            "1.5,7,0,0\n1.5,7,5.65,4\n");
  std::string pdf =
      "specimen.size_ratio,seed,strain_percent,f_over_mean_from,f_over_mean_to,"
      "count,probability,probability_density\n";
  std::string directions =
      "specimen.size_ratio,seed,strain_percent,plane,angle_from_deg,"
      "angle_to_deg,count,force_sum_N\n";
  for (const char* ratio : {"1.1", "1.5"}) {
    for (const char* strain : {"3.39", "5.65"}) {
      const int density = std::string(strain) == "5.65" ? 2 : 9;
      pdf += fmt::format("{},7,{},0.0,0.5,1,0.5,{}\n{},7,{},0.5,inf,1,0.5,0\n",
                         ratio,
                         strain,
                         density,
                         ratio,
                         strain);
      for (const char* plane : {"XOY", "XOZ", "YOZ"}) {
        for (int b = 0; b < 4; ++b) {
          directions += fmt::format(
              "{},7,{},{},{},{},{},1\n", ratio, strain, plane, 90 * b, 90 * b + 90, 1 + b);
        }
      }
    }
  }
  WriteFile(dir / "size" / "study_force_pdf.csv", pdf);
  WriteFile(dir / "size" / "study_directions.csv", directions);
  const ReportSummary size = WriteReport(dir / "size");
  ASSERT_EQ(size.figures.size(), 6u);  // peaks, curves, PDF, three roses
  const fs::path fig = dir / "size" / "figures" / "report";
  EXPECT_TRUE(Texts(ReadFile(fig / "study_peaks.svg")).count("paper (section 3.2, Figure 19)"));
  EXPECT_NE(ReadFile(fig / "study_peaks.dat").find("1.1 38.8\n1.3 17.72\n1.5 3.78\n"),
            std::string::npos);
  EXPECT_EQ(PlotCount(ReadFile(fig / "study_curves.svg")), 2);
  EXPECT_EQ(ReadFile(fig / "study_force_pdf.dat"),
            "# size_ratio 1.1 (seed 7)\n0.25 2\n\n\n# size_ratio 1.5 (seed 7)\n0.25 2\n\n\n");
  const std::string rose = ReadFile(fig / "study_rose_XOZ.svg");
  EXPECT_EQ(PlotCount(rose), 2);
  EXPECT_TRUE(Texts(rose).count("largest share 0.400"));  // 4 of 1 + 2 + 3 + 4

  WriteFile(dir / "lib" / "library.json", R"({"format_version": 1, "clumps": []})");
  WriteFile(
      dir / "lib" / "count_table.csv",
      "id,builder,spheres,volume_mm3,volume_error_vs_visual_hull,volume_error_vs_scaled_sections,"
      "iou_front,iou_left,iou_top\na,three-view,5,1,0,-0.2,1,1,1\na,three-view,10,1,0,-0.1,1,1,1\n"
      "b,three-view,5,1,0,-0.3,1,1,1\nb,three-view,10,1,0,-0.05,1,1,1\n");
  const ReportSummary lib = WriteReport(dir / "lib");
  EXPECT_EQ(lib.kind, FolderKind::kLibrary);
  ASSERT_EQ(lib.figures.size(), 1u);
  const std::string counts = ReadFile(lib.figures[0]);
  EXPECT_EQ(PlotCount(counts), 2);
  EXPECT_TRUE(Texts(counts).count("a"));
  EXPECT_TRUE(Texts(counts).count("spheres per clump"));

  // A clump's picture beside its three photographs, and its mesh in the viewer: each inline in
  // base64, checked against RFC 4648's own examples of the three paddings.
  WriteFile(dir / "lib" / "figures" / "a.svg", "<svg width=\"10\" height=\"10\"></svg>");
  WriteFile(dir / "lib" / "contours" / "a" / "front_qa_small.jpg", "any carnal pleas");
  WriteFile(dir / "lib" / "contours" / "a" / "left_qa_small.jpg", "any carnal pleasu");
  WriteFile(dir / "lib" / "contours" / "a" / "top_qa_small.jpg", "any carnal pleasur");
  WriteFile(dir / "lib" / "meshes" / "a.glb", "glTF");
  WriteFile(dir / "lib" / "meshes" / "library.glb", "the whole library: not shown");
  const std::string html = ReadFile(WriteReport(dir / "lib").html);
  for (const char* b64 : {"data:image/jpeg;base64,YW55IGNhcm5hbCBwbGVhcw==\"",
                          "data:image/jpeg;base64,YW55IGNhcm5hbCBwbGVhc3U=\"",
                          "data:image/jpeg;base64,YW55IGNhcm5hbCBwbGVhc3Vy\"",
                          "<figure class=\"clump\" id=\"clump-a\"><svg"}) {
    EXPECT_NE(html.find(b64), std::string::npos) << b64;
  }
  EXPECT_NE(html.find("<canvas>"), std::string::npos);
  if (html.find("id=\"viewer-meshes\"") != std::string::npos) {  // built with the viewer
    EXPECT_NE(html.find("id=\"viewer-meshes\">{\"a\": \"Z2xURg==\"}</script>"), std::string::npos);
    EXPECT_EQ(html.find("dGhlIHdob2xl"), std::string::npos);  // library.glb left out
  }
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
