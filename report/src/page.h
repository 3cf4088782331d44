#pragma once
// What the report's pages share (internal to the library): the page and its HTML parts
// (page.cc), a run folder's files as the page reads them (run_files.cc), and the figures' series
// that the run and study pages both draw (series.cc). Each kind of folder has its page:
// run_page.cc, library_page.cc, study_page.cc; report.cc picks one.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/report/figure.h"
#include "pebbledem/study/curve.h"

namespace pebbledem::report {
namespace fs = std::filesystem;

// A run's checkpoints, as its files name them: force_pdf_<s>.csv, directions_<s>.csv,
// vtk/force_chains_<s>.vtp, vtk/velocity_<s>.vtp, the strain s in percent (digits, a point,
// digits), sorted by strain. Taken from the folder, not from a list of the paper's strains,
// so a run with other compression.checkpoints_percent gets its figures. A name of any other
// form is not a checkpoint (and never reaches a figure's name or the page).
struct Checkpoint {
  double strain_percent;
  std::string label;  // as in the file names
};

using Rows = std::vector<std::vector<std::string>>;
using Row = std::vector<std::string>;

struct Page {
  std::string title;
  bool figure_titles = true;  // each figure's own title drawn on it (ReportOptions)
  std::vector<std::string> sections;
  std::vector<fs::path> figures;
};

// --- the page (page.cc) -------------------------------------------------------------------------

std::string Escape(const std::string& text);

// The index of the column `name` in the header row. Throws pebbledem::Error naming the file if
// there is none.
std::size_t ColumnIndex(const Rows& rows, const std::string& name, const fs::path& file);

// A named column of CSV cells as numbers (NaN where a cell is not one).
std::vector<double> NumberColumn(const Rows& rows, const std::string& name, const fs::path& file);

std::string HtmlTable(const fs::path& file, const std::string& caption);

// RFC 4648 base64, for images and meshes placed inline (data: URLs).
std::string Base64(const std::string& bytes);

// An SVG file's markup, without the XML prologue, to place inline.
std::string InlineSvg(const fs::path& svg);

void AddFigure(Page& page, Figure f, const fs::path& folder, const std::string& caption);

std::string Html(const Page& page);

// --- a run folder's files (run_files.cc) --------------------------------------------------------

std::vector<Checkpoint> RunCheckpoints(const fs::path& dir);

// The VTK file of `series` (force_chains, velocity) at checkpoint `c` of a run folder: the file
// its collection vtk/<series>.pvd gives that strain (within 0.005 %; runs number their files by
// checkpoint, force_chains_003.vtp), else the name runs before the collections used
// (vtk/force_chains_3.39.vtp). A name in the collection is untrusted: one that leaves vtk/
// (absolute, or with '..') throws pebbledem::Error naming the .pvd.
fs::path CheckpointVtkFile(const fs::path& dir, const std::string& series, const Checkpoint& c);

// The arrays of one of the solver's ASCII VTK XML files (vtk/*.vtp), each flattened and keyed by
// its Name ("Points" for the unnamed points array). Throws pebbledem::Error naming the file for
// a binary array or a number that does not parse.
std::map<std::string, std::vector<double>> ReadVtkArrays(const fs::path& file);

// The array `name`, or an empty one if the file has none.
const std::vector<double>& ArrayOrEmpty(const std::map<std::string, std::vector<double>>& arrays,
                                        const std::string& name);

const std::vector<double>& Array(const std::map<std::string, std::vector<double>>& arrays,
                                 const std::string& name,
                                 std::size_t size,
                                 const fs::path& file);

// --- series shared by the run and study pages (series.cc) ----------------------------------------

bool All(const Row&);

// The probability density of normalised forces from the rows (header first) that `keep`
// accepts, whose columns from `c` on are f_over_mean_from, f_over_mean_to ("inf" for the open
// last bin, left out), count, probability, probability_density.
Series PdfSeries(const Rows& rows,
                 std::size_t c,
                 const std::function<bool(const Row&)>& keep,
                 std::string title);

// One rose diagram in `plane`: each angle bin an arc at its share of the contacts, from
// the rows `keep` accepts, whose columns from `c` on are plane, angle_from_deg, angle_to_deg,
// count. Raises `largest` to the largest share.
Series RosePetal(const Rows& rows,
                 std::size_t c,
                 const std::string& plane,
                 const std::function<bool(const Row&)>& keep,
                 std::string title,
                 double& largest);

Figure CurvesFigure(std::string name, std::string title);

Series ReferenceSeries(const study::ReferenceCurve& reference, std::string title);

// The rose diagrams in the XOY, XOZ and YOZ planes, each with the petals `petals` gives for the
// plane (raising `largest` to the largest share); a plane with none is left out.
void AddRoses(Page& page,
              const fs::path& out,
              const std::string& name_prefix,
              const std::string& title_suffix,
              const std::function<std::vector<Series>(const std::string&, double&)>& petals,
              const std::function<std::string(const std::string&)>& caption);

// --- each kind of folder's page: its figures drawn into `out`, its sections added to `page` ------

void RunFigures(const fs::path& dir, const fs::path& out, Page& page);

void LibraryFigures(const fs::path& dir, const fs::path& out, Page& page);
void StudyFigures(const fs::path& dir, const fs::path& out, Page& page);

}  // namespace pebbledem::report
