// `pebbledem report DIR`: which kind of folder DIR is, and its page drawn into a staging folder
// and moved into DIR whole (report.h).
#include "pebbledem/report/report.h"

#include <fmt/format.h>

#include "page.h"
#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem::report {

std::string_view ToString(FolderKind kind) {
  return kFolderKindNames.Name(kind);
}

FolderKind DetectFolder(const fs::path& dir) {
  if (fs::is_regular_file(dir / "library.json")) return FolderKind::kLibrary;
  if (fs::is_regular_file(dir / "pressure_strain.csv")) return FolderKind::kRun;
  if (fs::is_regular_file(dir / "study.csv") || fs::is_regular_file(dir / "calibration.csv")) {
    return FolderKind::kStudy;
  }
  throw Error::BadFile(dir.string(),
                       "is not a clump library (library.json), a run (pressure_strain.csv) or a "
                       "study (study.csv, calibration.csv)");
}

ReportSummary WriteReport(const fs::path& dir, const ReportOptions& options) {
  ReportSummary summary;
  summary.kind = DetectFolder(dir);
  // The figures and the page into a staging folder beside DIR, moved into DIR once all are
  // drawn: a file that cannot be read half-way leaves DIR as it was (an earlier report kept).
  StagedFolder staged(dir);
  const fs::path out = staged.path() / "figures" / "report";
  Page page;
  // Titled by the folder and the one above it (demo-out/run: a run folder is often named "run").
  fs::path named = fs::absolute(dir).lexically_normal();
  if (named.filename().empty()) named = named.parent_path();  // DIR given with a trailing slash
  const std::string above = named.parent_path().filename().string();
  page.title = fmt::format("pebbledem {}: {}",
                           ToString(summary.kind),
                           above.empty() || above == "/" ? named.filename().string()
                                                         : above + "/" + named.filename().string());
  page.figure_titles = options.figure_titles;
  switch (summary.kind) {
    case FolderKind::kLibrary:
      LibraryFigures(dir, out, page);
      break;
    case FolderKind::kRun:
      RunFigures(dir, out, page);
      break;
    case FolderKind::kStudy:
      StudyFigures(dir, out, page);
      break;
  }
  WriteTextAtomically(staged.path() / "report.html", Html(page));
  staged.Commit(StagedFolder::Mode::kMerge);
  summary.html = dir / "report.html";
  for (const fs::path& svg : page.figures) summary.figures.push_back(staged.FinalPathOf(svg));
  return summary;
}

}  // namespace pebbledem::report
