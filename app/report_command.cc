// `pebbledem report DIR`: its options, and the page drawn by the report module.
#include <filesystem>
#include <memory>

#include <fmt/format.h>

#include "cli.h"
#include "pebbledem/report/report.h"

namespace pebbledem::app {

Subcommand AddReportCommand(CLI::App& app) {
  auto dir = std::make_shared<std::filesystem::path>();
  auto options = std::make_shared<report::ReportOptions>();
  auto* cmd = app.add_subcommand("report", "Figures and report.html for a library, run or study");
  cmd->add_option("DIR", *dir, "A clump library, run or study folder")->required();
  cmd->add_flag("!--no-titles",
                options->figure_titles,
                "Figures without their titles (for a paper, whose captions carry them)");
  return {cmd, [dir, options](const Context&) {
            const auto summary = report::WriteReport(*dir, *options);
            fmt::print("{} report: {} figures, {}\n",
                       report::ToString(summary.kind),
                       summary.figures.size(),
                       summary.html.string());
            return 0;
          }};
}

}  // namespace pebbledem::app
