// The friction calibration of the paper's section 3.1: a sweep of the friction coefficient, the
// RMSE of each simulated curve against the laboratory's, and a golden-section refinement.

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/study/study.h"
#include "study_tables.h"

namespace pebbledem::study {
namespace fs = std::filesystem;

namespace {

// Section 3.1 of the paper (reference/paper.md).
constexpr double kPaperFriction = 0.37;
constexpr double kPaperRmse_kPa = 3.37;  // simulation 1 against the laboratory curve
constexpr double kPaperRmse2_kPa = 3.43;
constexpr double kPaperPeak_kPa = 64.4;  // base case, friction 0.37
constexpr double kPaperStrains[6] = {0.0, 1.13, 2.26, 3.39, 4.52, 5.65};
// The laboratory curve at the checkpoints, as the paper's text gives it.
constexpr double kPaperLaboratoryAt[6] = {0.66, 2.32, 10.74, 21.55, 34.36, 58.54};

constexpr double kGolden = 0.6180339887498949;  // (sqrt(5) - 1) / 2

CalibrationPoint Evaluate(double friction,
                          std::vector<RunOutcome> runs,
                          const ReferenceCurve& reference,
                          double step,
                          bool refinement) {
  CalibrationPoint p;
  p.friction = friction;
  p.refinement = refinement;
  std::vector<double> rmse;
  std::vector<double> peak;
  for (const RunOutcome& r : runs) {
    p.rmse_kPa.push_back(r.finished ? Rmse(r.curve, reference, step)
                                    : std::numeric_limits<double>::quiet_NaN());
    if (!r.finished) continue;
    if (!r.valid) {  // its curve measures the specimen's defect, not the material
      ++p.invalid_runs;
      continue;
    }
    rmse.push_back(p.rmse_kPa.back());
    peak.push_back(r.peak_kPa);
  }
  p.mean_rmse_kPa = Mean(rmse);
  p.mean_peak_kPa = Mean(peak);
  p.runs = std::move(runs);
  return p;
}

// The runs of one friction value (all seeds), through the queue.
std::vector<CalibrationPoint> RunPoints(Study& study,
                                        const CalibrationOptions& options,
                                        const std::vector<std::uint64_t>& seeds,
                                        const std::vector<std::string>& values,
                                        const ReferenceCurve& reference,
                                        bool refinement) {
  std::vector<RunSpec> specs;
  for (const std::string& v : values) {
    for (std::uint64_t seed : seeds) specs.push_back(study.Spec(options.key, v, seed));
  }
  const std::vector<RunOutcome> outcomes = study.Execute(specs);
  std::vector<CalibrationPoint> points;
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::vector<RunOutcome> runs(outcomes.begin() + static_cast<long>(i * seeds.size()),
                                 outcomes.begin() + static_cast<long>((i + 1) * seeds.size()));
    points.push_back(Evaluate(specs[i * seeds.size()].number,
                              std::move(runs),
                              reference,
                              options.grid_step_percent,
                              refinement));
  }
  return points;
}

bool Better(double a, double b) {  // NaN (no finished run) is worst
  if (std::isnan(a)) return false;
  if (std::isnan(b)) return true;
  return a < b;
}

std::string FrictionText(double f) {
  return fmt::format("{:.4g}", f);
}

std::string Coefficients(const Polynomial5& p) {
  return fmt::format(
      "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}", p.a[0], p.a[1], p.a[2], p.a[3], p.a[4], p.a[5]);
}

}  // namespace

CalibrationResult Calibrate(Study& study,
                            const ReferenceCurve& reference,
                            const CalibrationOptions& options) {
  const std::vector<std::uint64_t> seeds =
      options.seeds.empty() ? std::vector<std::uint64_t>{study.base_seed()} : options.seeds;
  for (const std::string& v : options.values) {
    const double x = ParseNumber(v);
    if (!std::isfinite(x) || x < 0.0) {
      throw Error::BadValue("--friction", options.key, v, "a number >= 0");
    }
  }
  if (options.refine_steps == 1 || options.refine_steps < 0) {
    throw Error::BadValue("--refine",
                          "refine",
                          std::to_string(options.refine_steps),
                          "0 (no refinement) or at least 2 golden-section evaluations");
  }
  // One specimen per seed, pressed at every friction: the specimen's friction (which follows
  // material.friction unless given) fixed at the base configuration's.
  if (options.key == "material.friction") study.FixSpecimenFriction();
  CalibrationResult result;
  result.points = RunPoints(study, options, seeds, options.values, reference, false);

  // Golden-section search on the mean RMSE, inside the bracket of the sweep's best value and
  // its neighbours.
  if (options.refine_steps >= 2 && result.points.size() >= 2) {
    std::vector<std::pair<double, double>> sweep;  // (friction, mean RMSE), sorted
    for (const auto& p : result.points) sweep.emplace_back(p.friction, p.mean_rmse_kPa);
    std::sort(sweep.begin(), sweep.end());
    std::size_t best = 0;
    for (std::size_t i = 1; i < sweep.size(); ++i) {
      if (Better(sweep[i].second, sweep[best].second)) best = i;
    }
    double a = sweep[best > 0 ? best - 1 : 0].first;
    double b = sweep[std::min(best + 1, sweep.size() - 1)].first;
    double c = b - kGolden * (b - a);
    double d = a + kGolden * (b - a);
    auto first =
        RunPoints(study, options, seeds, {FrictionText(c), FrictionText(d)}, reference, true);
    double fc = first[0].mean_rmse_kPa;
    double fd = first[1].mean_rmse_kPa;
    for (auto& p : first) result.points.push_back(std::move(p));
    for (int step = 2; step < options.refine_steps; ++step) {
      double x = 0.0;
      if (Better(fc, fd) || (!Better(fd, fc) && c < d)) {
        b = d;
        d = c;
        fd = fc;
        c = b - kGolden * (b - a);
        x = c;
      } else {
        a = c;
        c = d;
        fc = fd;
        d = a + kGolden * (b - a);
        x = d;
      }
      auto next = RunPoints(study, options, seeds, {FrictionText(x)}, reference, true);
      (x == c ? fc : fd) = next[0].mean_rmse_kPa;
      result.points.push_back(std::move(next[0]));
    }
  }

  for (std::size_t i = 1; i < result.points.size(); ++i) {
    if (Better(result.points[i].mean_rmse_kPa, result.points[result.best].mean_rmse_kPa)) {
      result.best = i;
    }
  }
  {
    double lo = result.points.front().friction;
    double hi = lo;
    for (const auto& p : result.points) {
      lo = std::min(lo, p.friction);
      hi = std::max(hi, p.friction);
    }
    const double f = result.points[result.best].friction;
    result.best_at_sweep_end = result.points.size() > 1 && (f == lo || f == hi);
  }
  for (std::size_t s = 0; s < seeds.size(); ++s) {
    double best_rmse = std::numeric_limits<double>::quiet_NaN();
    double best_friction = std::numeric_limits<double>::quiet_NaN();
    for (const auto& p : result.points) {
      // NaN if the run did not finish or is not valid.
      const double e = p.runs[s].valid ? p.rmse_kPa[s] : std::numeric_limits<double>::quiet_NaN();
      if (Better(e, best_rmse)) {
        best_rmse = e;
        best_friction = p.friction;
      }
    }
    if (std::isfinite(best_friction)) result.best_per_seed.push_back(best_friction);
  }
  if (!result.best_per_seed.empty()) {
    result.best_per_seed_mean = Mean(result.best_per_seed);
    result.best_per_seed_std = StandardDeviation(result.best_per_seed);
  }
  for (const auto& p : result.points) {
    for (const auto& r : p.runs) {
      if (!r.finished) result.failures.push_back(r.spec.name + ": " + r.error);
      if (r.finished && !r.valid) {
        std::string why;
        for (const auto& reason : r.invalid_reasons) why += (why.empty() ? "" : "; ") + reason;
        result.invalid.push_back(r.spec.name + ": " + why);
      }
    }
  }
  return result;
}

void WriteCalibration(const Study& study,
                      const ReferenceCurve& reference,
                      const CalibrationOptions& options,
                      const CalibrationResult& result) {
  const fs::path& dir = study.folder();
  const double step = options.grid_step_percent;

  std::string runs = "friction,seed,rmse_kPa,peak_kPa,run,stage,status\n";
  std::string coefficients = "curve,friction,seed,a1,a2,a3,a4,a5,a6,fit_rmse_kPa\n";
  coefficients += fmt::format("{},,,{},{}\n",
                              CsvCell("reference: " + reference.name),
                              Coefficients(reference.polynomial),
                              FormatNumber(Rmse(reference.pressure_kPa,
                                                reference.polynomial,
                                                reference.min_strain_percent,
                                                reference.max_strain_percent,
                                                step)));
  std::string summary = "friction,stage,seeds_finished,mean_rmse_kPa,mean_peak_kPa\n";
  for (const CalibrationPoint& p : result.points) {
    int finished = 0;
    for (std::size_t k = 0; k < p.runs.size(); ++k) {
      const RunOutcome& r = p.runs[k];
      const std::string rel = fs::relative(r.folder, dir).string();
      if (r.finished) {
        ++finished;
        runs += fmt::format("{},{},{:.6g},{:.6g},{},{},{}\n",
                            FrictionText(p.friction),
                            r.spec.seed,
                            p.rmse_kPa[k],
                            r.peak_kPa,
                            CsvCell(rel),
                            p.refinement ? "refinement" : "sweep",
                            r.valid ? "finished" : "invalid");
        if (r.curve.strain_percent.size() >= 6) {
          const Polynomial5 fit = FitPolynomial5(r.curve);
          coefficients += fmt::format("{},{},{},{},{:.6g}\n",
                                      CsvCell(r.spec.name),
                                      FrictionText(p.friction),
                                      r.spec.seed,
                                      Coefficients(fit),
                                      Rmse([&r](double x) { return r.curve.At(x); },
                                           fit,
                                           r.curve.MinStrain(),
                                           r.curve.MaxStrain(),
                                           step));
        }
      } else {
        runs += fmt::format("{},{},,,{},{},{}\n",
                            FrictionText(p.friction),
                            r.spec.seed,
                            CsvCell(rel),
                            p.refinement ? "refinement" : "sweep",
                            CsvCell("failed: " + r.error));
      }
    }
    summary += fmt::format("{},{},{},{},{}\n",
                           FrictionText(p.friction),
                           p.refinement ? "refinement" : "sweep",
                           finished,
                           FormatNumber(p.mean_rmse_kPa),
                           FormatNumber(p.mean_peak_kPa));
  }
  WriteTextAtomically(dir / "calibration.csv", runs);
  WriteTextAtomically(dir / "calibration_summary.csv", summary);
  WriteTextAtomically(dir / "coefficients.csv", coefficients);

  const CalibrationPoint& best = result.points.at(result.best);
  nlohmann::json j;
  j["format_version"] = 1;
  j["key"] = options.key;
  j["reference"] = {{"name", reference.name},
                    {"min_strain_percent", reference.min_strain_percent},
                    {"max_strain_percent", reference.max_strain_percent}};
  j["rmse"] = {{"grid_step_percent", step},
               {"definition",
                "root mean square of simulated minus reference pressure on a uniform strain grid "
                "over the common range, both ends included"}};
  j["sweep"] = options.values;
  j["refine_steps"] = options.refine_steps;
  j["best_friction"] = best.friction;
  j["best_mean_rmse_kPa"] = std::isfinite(best.mean_rmse_kPa) ? nlohmann::json(best.mean_rmse_kPa)
                                                              : nlohmann::json(nullptr);
  j["best_mean_peak_kPa"] = std::isfinite(best.mean_peak_kPa) ? nlohmann::json(best.mean_peak_kPa)
                                                              : nlohmann::json(nullptr);
  j["best_friction_per_seed"] = result.best_per_seed;
  j["best_friction_per_seed_mean"] = result.best_per_seed_mean;
  j["best_friction_per_seed_std"] = result.best_per_seed_std;
  j["best_at_sweep_end"] = result.best_at_sweep_end;
  j["failures"] = result.failures;
  j["invalid_runs"] = result.invalid;
  WriteTextAtomically(dir / "calibration.json", j.dump(2) + "\n");

  // Against the paper: its calibration, its RMSE (recomputed from its Table 1 with this code),
  // and its laboratory curve at the checkpoints.
  std::vector<ComparisonRow> rows;
  const bool paper_reference = reference.name == "paper-laboratory";
  rows.push_back({"calibrated friction", "least RMSE", kPaperFriction, best.friction, ""});
  rows.push_back(
      {"RMSE of the calibrated curve",
       paper_reference ? "against the laboratory curve (Table 1)" : "against " + reference.name,
       kPaperRmse_kPa,
       best.mean_rmse_kPa,
       "kPa"});
  rows.push_back(
      {"peak pressure", "calibrated friction", kPaperPeak_kPa, best.mean_peak_kPa, "kPa"});
  const ReferenceCurve lab = PaperLaboratoryReference();
  for (int which = 1; which <= 2; ++which) {
    const ReferenceCurve sim = PaperSimulationReference(which);
    rows.push_back({fmt::format("RMSE of the paper's simulation {} (Table 1), recomputed", which),
                    "against the laboratory curve",
                    which == 1 ? kPaperRmse_kPa : kPaperRmse2_kPa,
                    Rmse(sim.pressure_kPa, lab.pressure_kPa, 0.0, 5.65, step),
                    "kPa"});
  }
  for (int s = 0; s < 6; ++s) {
    rows.push_back({"laboratory pressure (Table 1 polynomial)",
                    fmt::format("strain {} %", kPaperStrains[s]),
                    kPaperLaboratoryAt[s],
                    lab.polynomial(kPaperStrains[s]),
                    "kPa"});
  }
  for (int s = 0; s < 6; ++s) {
    std::vector<double> at;
    for (const RunOutcome& r : best.runs) {
      if (r.finished) at.push_back(r.curve.At(kPaperStrains[s]));
    }
    rows.push_back({"simulated pressure at the calibrated friction (paper: the laboratory's)",
                    fmt::format("strain {} %", kPaperStrains[s]),
                    kPaperLaboratoryAt[s],
                    Mean(at),
                    "kPa"});
  }
  // The specimens' density: it decides the curve as much as the friction does
  // (docs/compression-test.md, "Density, controlled"), and the paper states none.
  std::vector<double> bulk, interior, making;
  for (const auto& point : result.points) {
    for (const RunOutcome& r : point.runs) {
      if (!r.finished) continue;
      if (std::isfinite(r.porosity_bulk)) bulk.push_back(r.porosity_bulk);
      if (std::isfinite(r.porosity_interior)) interior.push_back(r.porosity_interior);
      if (std::isfinite(r.making_friction)) making.push_back(r.making_friction);
    }
  }
  const auto range = [](std::vector<double> v) {
    if (v.empty()) return std::string("not recorded");
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return fmt::format("{:.3f} to {:.3f}", *lo, *hi);
  };
  const std::string density = fmt::format(
      "specimens (every finished run): bulk porosity {}, interior {}, made at friction {}; the "
      "paper states no porosity.",
      range(bulk),
      range(interior),
      range(making));
  WriteComparison(dir,
                  "Friction calibration against Liu, Liu & Bai (2024), section 3.1",
                  rows,
                  {density,
                   "paper: the figures as printed (reference/paper.md); the two recomputed RMSEs "
                   "and the laboratory pressures are this program's evaluation of the paper's "
                   "Table 1 polynomials, set beside the printed values.",
                   fmt::format("RMSE on a uniform grid of {} % strain over the common range of "
                               "the two curves.",
                               step),
                   paper_reference ? "reference: the paper's laboratory curve (Table 1, test)."
                                   : "reference: " + reference.name +
                                         " (not the paper's: the paper's RMSE and peak are "
                                         "shown for scale only)."});
}

}  // namespace pebbledem::study
