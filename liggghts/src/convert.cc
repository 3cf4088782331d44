// LIGGGHTS's output into the run folder's files (liggghts.h).

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/metadata.h"
#include "pebbledem/liggghts/liggghts.h"
#include "pebbledem/solver/micro_analysis.h"
#include "pebbledem/solver/pressure_strain.h"

namespace pebbledem::liggghts {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> Lines(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw Error::BadFile(file.string(), "not found: LIGGGHTS did not write it");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// The numbers of a LAMMPS dump's data rows (after the ITEM: ATOMS or ITEM: ENTRIES line), each
// checked to have `columns` values.
std::vector<std::vector<double>> DumpRows(const fs::path& file, std::size_t columns) {
  const std::vector<std::string> lines = Lines(file);
  std::vector<std::vector<double>> rows;
  bool data = false;
  for (const std::string& line : lines) {
    if (line.rfind("ITEM:", 0) == 0) {
      data = line.rfind("ITEM: ATOMS", 0) == 0 || line.rfind("ITEM: ENTRIES", 0) == 0;
      if (data) rows.clear();  // a second snapshot replaces the first
      continue;
    }
    if (!data || line.empty()) continue;
    std::istringstream in(line);
    std::vector<double> row;
    double v = 0.0;
    while (in >> v) row.push_back(v);
    if (row.size() != columns) {
      throw Error::BadFile(file.string(),
                           fmt::format("a row of {} values: expected {}", row.size(), columns));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

struct LogFacts {
  int clumps = -1;
  double mass_kg = 0.0;
  double plate_start_m = std::nan("");
};

LogFacts ReadLog(const fs::path& file) {
  LogFacts f;
  for (const std::string& line : Lines(file)) {
    // " - a total of 87 particle templates (mass 2.843664e+00) inserted so far."
    const std::string total = "a total of ";
    if (const std::size_t at = line.find(total); at != std::string::npos) {
      std::istringstream in(line.substr(at + total.size()));
      std::string word;
      in >> f.clumps >> word >> word >> word;  // "particle" "templates" "(mass"
      in >> f.mass_kg;
    }
    const std::string plate = "pebbledem: plate starts at z = ";
    if (line.rfind(plate, 0) == 0) f.plate_start_m = std::stod(line.substr(plate.size()));
  }
  if (f.clumps < 0) throw Error::BadFile(file.string(), "reports no particle insertion");
  if (std::isnan(f.plate_start_m)) {
    throw Error::BadFile(file.string(), "does not say where the plate started");
  }
  return f;
}

}  // namespace

LiggghtsRun ConvertOutput(const fs::path& folder,
                          const solver::CompressionTestOptions& o,
                          const fs::path& run) {
  if (!fs::is_regular_file(folder / "deck.json")) {
    throw Error::BadFile((folder / "deck.json").string(), "not found: the deck's plan is needed");
  }
  // The deck's plan, as `simulate --engine liggghts` wrote it; a hand-edited or damaged one is
  // refused naming the file (nlohmann's own exception named none).
  const fs::path plan = folder / "deck.json";
  double v = 0.0, dt = 0.0;
  std::vector<double> template_mass;
  try {
    const nlohmann::json deck = nlohmann::json::parse(std::ifstream(plan));
    v = deck.at("plate_speed_m_s").get<double>();
    dt = deck.at("time_step_test_s").get<double>();
    template_mass = deck.at("template_mass_kg").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw Error::BadFile(
        plan.string(),
        fmt::format("is not the deck's plan as simulate wrote it (plate_speed_m_s, "
                    "time_step_test_s, template_mass_kg): {}",
                    e.what()));
  }
  const double layer = o.layer_thickness_m;
  const double area = o.plate_length_m * o.plate_width_m;

  LiggghtsRun r;
  const LogFacts log = ReadLog(folder / "liggghts.out");
  r.rained_clumps = log.clumps;
  r.rained_mass_kg = log.mass_kg;
  r.plate_start_m = log.plate_start_m;
  // The clumps left after levelling: each body's mass as LIGGGHTS integrates it, and its
  // template, whose exact mass the deck gave.
  for (const auto& row : DumpRows(folder / "specimen_bodies.txt", 2)) {
    ++r.clumps;
    r.mass_kg += row[0];
    const long type = std::lround(row[1]);
    if (type < 1 || type > static_cast<long>(template_mass.size())) {
      throw Error::BadFile(
          (folder / "specimen_bodies.txt").string(),
          fmt::format("a clump of type {}: expected 1 to {}", type, template_mass.size()));
    }
    r.template_mass_kg += template_mass[static_cast<std::size_t>(type - 1)];
  }

  // The settled specimen: id x y z radius per sphere.
  std::vector<Eigen::Vector4d> spheres;
  for (const auto& row : DumpRows(folder / "specimen_spheres.txt", 5)) {
    spheres.emplace_back(row[1], row[2], row[3], row[4]);
  }
  r.spheres = static_cast<int>(spheres.size());
  const double mean_diameter =
      2.0 * std::cbrt(3.0 * r.mass_kg / o.density_kg_m3 / (4.0 * M_PI * std::max(1, r.clumps)));
  const solver::SurfaceHeight surface =
      solver::MeasureSurface(spheres, o.container_length_m, o.container_width_m, mean_diameter);
  r.surface_mean_m = surface.mean_m;
  r.surface_max_m = surface.max_m;

  // The curve: fix ave/time rows "step mean-force", the strain at each row's end; the columns
  // LIGGGHTS does not give left empty (solver::PressureStrainRow).
  std::vector<solver::PressureStrainRow> curve(1);
  curve[0].time_s = 0.0;
  curve[0].step = 0.0;
  curve[0].plate_speed_mm_per_min = v * 60'000.0;
  for (const std::string& line : Lines(folder / "plate_force.txt")) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    double step = 0.0, force = 0.0;
    if (!(in >> step >> force)) {
      throw Error::BadFile((folder / "plate_force.txt").string(),
                           fmt::format("the row '{}': expected a step and a force", line));
    }
    const double penetration = step * dt * v;
    const double pressure_kPa = force / area / 1000.0;
    r.peak_pressure_kPa = std::max(r.peak_pressure_kPa, pressure_kPa);
    r.final_pressure_kPa = pressure_kPa;
    solver::PressureStrainRow row;
    row.strain_percent = 100.0 * penetration / layer;
    row.penetration_mm = 1000.0 * penetration;
    row.pressure_kPa = pressure_kPa;
    row.plate_force_N = force;
    row.time_s = step * dt;
    row.step = step;
    row.plate_speed_mm_per_min = v * 60'000.0;
    curve.push_back(row);
  }
  fs::create_directories(run);
  solver::WritePressureStrainCsv(run / "pressure_strain.csv", curve);

  // The contacts at each checkpoint: pos (6), id (3), force (3), force_normal (3),
  // force_tangential (3), contactPoint (3), ms_id (2) per pair; each pair once.
  std::vector<solver::ContactForceSummary> table;
  for (std::size_t i = 0; i < o.checkpoints_percent.size(); ++i) {
    const std::string label = solver::StrainLabel(o.checkpoints_percent[i]);
    const fs::path file = folder / fmt::format("contacts_{}.txt", label);
    std::vector<solver::ContactRecord> contacts;
    std::set<std::pair<long, long>> seen;
    for (const auto& row : DumpRows(file, 23)) {
      const long a = std::lround(row[6]), b = std::lround(row[7]);
      if (!seen.insert({std::min(a, b), std::max(a, b)}).second) continue;
      if (std::lround(row[21]) == std::lround(row[22])) continue;  // one body's own spheres
      solver::ContactRecord c;
      c.clump_a = static_cast<int>(std::lround(row[21]));
      c.clump_b = static_cast<int>(std::lround(row[22]));
      c.point = {row[18], row[19], row[20]};
      const Eigen::Vector3d d(row[3] - row[0], row[4] - row[1], row[5] - row[2]);
      c.normal = d.normalized();
      c.force_on_a = {row[9], row[10], row[11]};
      c.normal_force = Eigen::Vector3d(row[12], row[13], row[14]).norm();
      c.tangential_force = Eigen::Vector3d(row[15], row[16], row[17]).norm();
      contacts.push_back(c);
    }
    solver::WriteContactsCsv(run / fmt::format("contacts_{}.csv", label), contacts);
    solver::WriteForcePdfCsv(run / fmt::format("force_pdf_{}.csv", label), contacts);
    solver::WriteDirectionsCsv(run / fmt::format("directions_{}.csv", label), contacts);
    table.push_back(solver::SummariseContactForces(o.checkpoints_percent[i], contacts));
  }
  solver::WriteContactForceTable(run / "contact_forces.csv", table);

  nlohmann::ordered_json s;
  s["engine"] = "liggghts";
  s["rained_clumps"] = r.rained_clumps;
  s["rained_mass_kg"] = r.rained_mass_kg;
  s["clumps"] = r.clumps;
  s["spheres"] = r.spheres;
  s["mass_kg"] = r.mass_kg;
  s["mass_from_templates_kg"] = r.template_mass_kg;
  s["surface_mean_m"] = r.surface_mean_m;
  s["surface_max_m"] = r.surface_max_m;
  s["plate_start_m"] = r.plate_start_m;
  s["mean_diameter_m"] = mean_diameter;
  WriteTextAtomically(run / "specimen.json", s.dump(2) + "\n");
  return r;
}

void WriteRunMetadata(const fs::path& run,
                      const solver::CompressionTestOptions& options,
                      const DeckSummary& deck,
                      const LiggghtsRun& r,
                      const solver::RunInvocation& invocation,
                      double engine_s,
                      double total_s) {
  RunMetadata meta = solver::SimulateMetadata(options, invocation);
  meta.timings_s = {{"liggghts", engine_s}, {"total", total_s}};
  meta.assumptions = deck.differences;
  meta.notes = {{"engine", "liggghts"},
                {"mpi_processes", invocation.threads},
                {"clumps", r.clumps},
                {"spheres", r.spheres},
                {"mass_kg", r.mass_kg},
                {"planned_mass_kg", deck.planned_mass_kg},
                {"surface_mean_mm", 1e3 * r.surface_mean_m},
                {"surface_max_mm", 1e3 * r.surface_max_m},
                {"peak_pressure_kPa", r.peak_pressure_kPa},
                {"time_step_deposition_s", deck.time_step_deposition_s},
                {"time_step_test_s", deck.time_step_test_s}};
  pebbledem::WriteRunMetadata(run / "metadata.json", meta);
}

}  // namespace pebbledem::liggghts
