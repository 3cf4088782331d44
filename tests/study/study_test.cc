// The study library: the RMSE against the paper's Table 1, eq. (5) fits, reference curves, the
// value lists, and the calibration and sweep machinery driven by an executor that writes known
// curves (so the minimum is known analytically).

#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/core/config.h"
#include "pebbledem/core/error.h"
#include "pebbledem/study/curve.h"
#include "pebbledem/study/study.h"

namespace pebbledem::study {
namespace {

namespace fs = std::filesystem;
using pebbledem::testing::ErrorOf;
using pebbledem::testing::ReadFile;
using pebbledem::testing::TempDir;
using pebbledem::testing::WriteFile;

TEST(Rmse, ReproducesThePapersTable1Figures) {
  // Paper, section 3.1: simulations 1 and 2 against the laboratory curve, 3.37 and 3.43 kPa
  // (printed to two decimals: within 0.005).
  const ReferenceCurve lab = PaperLaboratoryReference();
  const ReferenceCurve sim1 = PaperSimulationReference(1);
  const ReferenceCurve sim2 = PaperSimulationReference(2);
  EXPECT_NEAR(Rmse(sim1.pressure_kPa, lab.pressure_kPa, 0.0, 5.65), 3.37, 0.005);
  EXPECT_NEAR(Rmse(sim2.pressure_kPa, lab.pressure_kPa, 0.0, 5.65), 3.43, 0.005);
  // As tabulated curves read between records, the same figures.
  Curve tabulated;
  for (int i = 0; i <= 565; ++i) {
    tabulated.strain_percent.push_back(0.01 * i);
    tabulated.pressure_kPa.push_back(sim1.polynomial(0.01 * i));
  }
  EXPECT_NEAR(Rmse(tabulated, lab), 3.37, 0.005);
}

TEST(Rmse, LaboratoryPolynomialGivesThePapersCheckpointPressures) {
  // reference/paper.md: 0.66, 2.32, 10.74, 21.55, 34.36, 58.54 kPa at the six checkpoints.
  const Polynomial5 lab = PaperLaboratoryReference().polynomial;
  const double strain[6] = {0.0, 1.13, 2.26, 3.39, 4.52, 5.65};
  const double printed[6] = {0.66, 2.32, 10.74, 21.55, 34.36, 58.54};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(lab(strain[i]), printed[i], 0.006) << strain[i];
}

TEST(Rmse, MatchesAnalyticValues) {
  auto zero = [](double) { return 0.0; };
  // A constant offset: exactly the offset.
  EXPECT_NEAR(
      Rmse([](double x) { return x + 2.0; }, [](double x) { return x; }, 0.0, 5.0), 2.0, 1e-12);
  // f = x on [0, 1]: sqrt(1/3) in the continuum; the grid of 101 points gives
  // sqrt((2n + 1) / (6 n)) with n = 100 intervals (the mean of (i / n)^2, i = 0..n).
  EXPECT_NEAR(Rmse([](double x) { return x; }, zero, 0.0, 1.0), std::sqrt(201.0 / 600.0), 1e-12);
  EXPECT_NE(ErrorOf([&] { Rmse(zero, zero, 2.0, 1.0); }).find("no common range"),
            std::string::npos);
}

TEST(FitPolynomial5, RecoversTheCoefficientsOfSampledPolynomials) {
  for (int which = 1; which <= 2; ++which) {
    const Polynomial5 truth = PaperSimulationReference(which).polynomial;
    Curve c;
    for (int i = 0; i <= 565; ++i) {
      c.strain_percent.push_back(0.01 * i);
      c.pressure_kPa.push_back(truth(0.01 * i));
    }
    const Polynomial5 fit = FitPolynomial5(c);
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(fit.a[static_cast<std::size_t>(j)],
                  truth.a[static_cast<std::size_t>(j)],
                  1e-7 * (1.0 + std::abs(truth.a[static_cast<std::size_t>(j)])));
    }
  }
  Curve few;
  few.strain_percent = {0, 1, 2};
  few.pressure_kPa = {0, 1, 2};
  EXPECT_NE(ErrorOf([&] { FitPolynomial5(few); }).find("at least 6 points"), std::string::npos);
}

TEST(Reference, CsvAndTomlReferencesAndTheirErrors) {
  TempDir dir;
  WriteFile(dir / "lab.csv", "# a lab curve\nstrain (%),pressure (kPa)\n0,0\n1,2\n2,8\n");
  const ReferenceCurve csv = LoadReference((dir / "lab.csv").string());
  EXPECT_DOUBLE_EQ(csv.max_strain_percent, 2.0);
  EXPECT_DOUBLE_EQ(csv.pressure_kPa(1.5), 5.0);  // linear between rows

  WriteFile(dir / "bad.csv", "strain_percent,pressure_kPa\n0,0\n1,abc\n");
  EXPECT_EQ(ErrorOf([&] { LoadReference((dir / "bad.csv").string()); }),
            (dir / "bad.csv").string() + ": line 3 pressure_kPa = abc: expected a finite number");
  WriteFile(dir / "down.csv", "strain_percent,pressure_kPa\n1,0\n0.5,1\n");
  EXPECT_NE(ErrorOf([&] {
              LoadReference((dir / "down.csv").string());
            }).find("strains increasing from row to row"),
            std::string::npos);
  WriteFile(dir / "nohead.csv", "a,b\n0,0\n1,1\n");
  EXPECT_NE(ErrorOf([&] {
              LoadReference((dir / "nohead.csv").string());
            }).find("expected a strain column and a pressure column"),
            std::string::npos);

  WriteFile(dir / "poly.toml", "coefficients = [0, 0, 0, 1, 0, 0]\nmax_strain_percent = 4\n");
  const ReferenceCurve toml = LoadReference((dir / "poly.toml").string());
  EXPECT_DOUBLE_EQ(toml.pressure_kPa(3.0), 9.0);
  EXPECT_DOUBLE_EQ(toml.max_strain_percent, 4.0);
  WriteFile(dir / "short.toml", "coefficients = [1, 2]\n");
  EXPECT_NE(ErrorOf([&] {
              LoadReference((dir / "short.toml").string());
            }).find("coefficients: has 2 numbers: expected the six of eq. (5)"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { LoadReference("curve.txt"); }).find("expected \"paper\""),
            std::string::npos);
  EXPECT_EQ(LoadReference("paper").name, "paper-laboratory");
}

TEST(Values, ListsAndRangesWithoutRoundingNoise) {
  EXPECT_EQ(ParseValues("--friction", "0.1:0.5:0.1"),
            (std::vector<std::string>{"0.1", "0.2", "0.3", "0.4", "0.5"}));
  EXPECT_EQ(ParseValues("--ratios", "1.0, 1.1,1.3"),
            (std::vector<std::string>{"1.0", "1.1", "1.3"}));
  EXPECT_EQ(ParseSeeds("--seeds", "1:3:1"), (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_NE(ErrorOf([] { ParseValues("--friction", "0.5:0.1:0.1"); }).find("FROM <= TO"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseValues("--friction", "0.1,0.1"); }).find("each value once"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseSeeds("--seeds", "1.5"); }).find("a non-negative integer"),
            std::string::npos);
}

// An executor that stands for the compression test: it reads the run's friction and size ratio
// from its configuration and writes pressure = 10 friction strain^2 / ratio, the run folder's
// curve and Table 2, and metadata.json last (as `pebbledem simulate` does). Counts its calls.
struct FakeRuns {
  std::mutex mutex;
  int calls = 0;
  std::map<double, int> fail_at;  // friction -> exit code (-1: the executor throws)
  std::set<double> invalid_at;    // friction -> the run finishes with an invalid verdict
  // Each call's run folder name and the folder of the specimen it was given (empty: none).
  std::vector<std::pair<std::string, std::string>> requests;

  RunExecutor Executor() {
    return [this](const RunRequest& r) {
      ConfigReader config = ConfigReader::FromFile(r.config);
      const double mu = config.Number("material.friction", 0.0);
      const double ratio = config.Number("specimen.size_ratio", 1.0);
      {
        const std::lock_guard<std::mutex> lock(mutex);
        ++calls;
        requests.emplace_back(r.folder.filename().string(),
                              r.specimen.empty() ? "" : r.specimen.filename().string());
        for (const auto& [f, code] : fail_at) {
          if (std::abs(f - mu) < 1e-12 && code < 0) throw Error("cannot start the run");
          if (std::abs(f - mu) < 1e-12) return code;
        }
      }
      std::string curve = "strain_percent,penetration_mm,pressure_kPa,plate_force_N\n";
      for (int i = 0; i <= 565; ++i) {
        const double x = 0.01 * i;
        curve += fmt::format("{},0,{},0\n", x, 10.0 * mu * x * x / ratio);
      }
      WriteFile(r.folder / "pressure_strain.csv", curve);
      if (r.specimen.empty()) WriteFile(r.folder / "specimen" / "driver.json", "{}\n");
      WriteFile(r.folder / "contact_forces.csv",
                fmt::format("strain_percent,mean_tangential_N,mean_normal_N,mean_resultant_N,"
                            "share_tangential_sq,share_normal_sq,contacts\n0,{0},{0},{0},0.1,0.9,"
                            "10\n5.65,{0},{0},{0},0.1,0.9,10\n",
                            ratio));
      bool invalid = false;
      for (double f : invalid_at) invalid = invalid || std::abs(f - mu) < 1e-12;
      // The specimen's figures as simulate writes them (the bulk porosity made to follow the
      // friction here, so that the calibration's range of them is seen).
      const std::string notes = fmt::format(
          "\"notes\": {{\"porosity_bulk\": {}, \"porosity\": 0.4, \"making_friction\": 0.237, "
          "\"peak_friction_angle_deg\": {}}}",
          0.4 + 0.1 * mu,
          30.0 + 10.0 * ratio);
      WriteFile(r.folder / "metadata.json",
                invalid ? "{\"validity\": {\"valid\": false, \"reasons\": [\"a column\"]}, " +
                              notes + "}\n"
                        : "{\"validity\": {\"valid\": true, \"reasons\": []}, " + notes + "}\n");
      return 0;
    };
  }
};

void WriteBase(const fs::path& file, const std::string& extra = "") {
  WriteFile(file,
            "library = \"" PEBBLEDEM_SAMPLES_DIR
            "/library\"\nseed = 3\n[material]\n"
            "friction = 0.37\n" +
                extra);
}

ReferenceCurve QuadraticReference(double mu) {
  ReferenceCurve r;
  r.name = "synthetic";
  r.pressure_kPa = [mu](double x) { return 10.0 * mu * x * x; };
  r.max_strain_percent = 5.65;
  return r;
}

TEST(Calibrate, SweepFindsTheNearestValueAndRefinementNarrowsIt) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  Study study(dir / "base.toml", dir / "cal", {2, 0, false}, fake.Executor());
  CalibrationOptions options;
  options.values = ParseValues("--friction", "0.1:0.9:0.2");
  const CalibrationResult sweep = Calibrate(study, QuadraticReference(0.47), options);
  ASSERT_EQ(sweep.points.size(), 5u);
  EXPECT_DOUBLE_EQ(sweep.points[sweep.best].friction, 0.5);
  EXPECT_FALSE(sweep.best_at_sweep_end);
  // RMSE = 10 |mu - 0.47| rms(x^2) over the grid: at mu = 0.5, 0.3 rms(x^2).
  double sum = 0.0;
  for (int i = 0; i <= 565; ++i) sum += std::pow(0.01 * i, 4);
  EXPECT_NEAR(sweep.points[sweep.best].mean_rmse_kPa, 0.3 * std::sqrt(sum / 566.0), 1e-6);
  EXPECT_EQ(fake.calls, 5);

  // Again with a refinement: the five sweep runs are kept (not run again), six golden-section
  // steps narrow [0.3, 0.7] to 0.4 x 0.618^5 = 0.036 around 0.47.
  options.refine_steps = 6;
  const CalibrationResult refined = Calibrate(study, QuadraticReference(0.47), options);
  EXPECT_EQ(fake.calls, 5 + 6);
  ASSERT_EQ(refined.points.size(), 11u);
  EXPECT_NEAR(refined.points[refined.best].friction, 0.47, 0.02);
  WriteCalibration(study, QuadraticReference(0.47), options, refined);
  const std::string table = ReadFile(dir / "cal" / "calibration.csv");
  EXPECT_EQ(table.rfind("friction,seed,rmse_kPa,peak_kPa,run", 0), 0u);
  EXPECT_NE(table.find("0.5,3,"), std::string::npos);  // the configuration's seed
  const std::string comparison = ReadFile(dir / "cal" / "comparison.csv");
  EXPECT_NE(comparison.find("calibrated friction,least RMSE,,0.37,"), std::string::npos);
  // The specimens' density beside it, over every finished run (frictions 0.1 to 0.9 here).
  EXPECT_NE(ReadFile(dir / "cal" / "comparison.md")
                .find("specimens (every finished run): bulk porosity 0.410 to 0.490, interior "
                      "0.400 to 0.400, made at friction 0.237 to 0.237; the paper states no "
                      "porosity."),
            std::string::npos);
  const std::string coefficients = ReadFile(dir / "cal" / "coefficients.csv");
  // The eq. (5) fit of run friction=0.5: a4 = 10 x 0.5 = 5, the rest 0.
  EXPECT_NE(coefficients.find("friction=0.5_seed3,0.5,3,"), std::string::npos);
}

TEST(Calibrate, EachSeedsSpecimenIsMadeOnceAndPressedAtEveryFriction) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  Study study(dir / "base.toml", dir / "cal", {2, 0, false}, fake.Executor());
  CalibrationOptions options;
  options.values = {"0.3", "0.5", "0.7"};
  options.seeds = {1, 2};
  Calibrate(study, QuadraticReference(0.47), options);
  ASSERT_EQ(fake.requests.size(), 6u);
  // The first friction of each seed makes the specimen (first, before any press), the others
  // press it.
  std::map<std::string, std::string> from(fake.requests.begin(), fake.requests.end());
  EXPECT_EQ(from.at("friction=0.3_seed1"), "");
  EXPECT_EQ(from.at("friction=0.3_seed2"), "");
  EXPECT_EQ(from.at("friction=0.5_seed1"), "friction=0.3_seed1");
  EXPECT_EQ(from.at("friction=0.7_seed1"), "friction=0.3_seed1");
  EXPECT_EQ(from.at("friction=0.7_seed2"), "friction=0.3_seed2");
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(fake.requests[i].second, "") << i;
  // The specimen's friction is the base configuration's, written into every run's config.
  EXPECT_NE(ReadFile(dir / "cal" / "configs" / "friction=0.7_seed2.toml")
                .find("with deposition.friction = 0.37, deposition.wall_friction = 0.37, "
                      "material.friction = 0.7"),
            std::string::npos);
  // A size study changes the specimen: every run makes its own.
  Study sizes(dir / "base.toml", dir / "sizes", {2, 0, false}, fake.Executor());
  SweepOptions sweep;
  sweep.key = "specimen.size_ratio";
  sweep.values = {"1.1", "1.3"};
  RunSweep(sizes, sweep);
  ASSERT_EQ(fake.requests.size(), 8u);
  EXPECT_EQ(fake.requests[6].second, "");
  EXPECT_EQ(fake.requests[7].second, "");
}

TEST(Calibrate, AFailedRunIsReportedAndTheOthersGoOn) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  fake.fail_at[0.5] = 3;
  fake.fail_at[0.7] = -1;
  Study study(dir / "base.toml", dir / "cal", {1, 0, false}, fake.Executor());
  CalibrationOptions options;
  options.values = {"0.1", "0.5", "0.7", "0.9"};
  options.seeds = {1, 2};
  const CalibrationResult r = Calibrate(study, QuadraticReference(0.47), options);
  ASSERT_EQ(r.failures.size(), 4u);
  EXPECT_NE(r.failures[0].find("friction=0.5_seed1: exit code 3"), std::string::npos);
  EXPECT_NE(r.failures[2].find("friction=0.7_seed1: cannot start the run"), std::string::npos);
  EXPECT_DOUBLE_EQ(r.points[r.best].friction, 0.1);  // |0.1 - 0.47| < |0.9 - 0.47|
  EXPECT_TRUE(r.best_at_sweep_end);
  EXPECT_EQ(r.best_per_seed, (std::vector<double>{0.1, 0.1}));
}

TEST(Calibrate, AnInvalidRunIsNeverTheBestAndIsNamed) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  fake.invalid_at.insert(0.5);  // the least RMSE (|0.5 - 0.47|), but its specimen jammed
  Study study(dir / "base.toml", dir / "cal", {1, 0, false}, fake.Executor());
  CalibrationOptions options;
  options.values = {"0.1", "0.3", "0.5", "0.7"};
  options.seeds = {1, 2};
  const CalibrationResult r = Calibrate(study, QuadraticReference(0.47), options);
  EXPECT_TRUE(r.failures.empty());
  // The next nearest valid value, 0.3 (|0.3 - 0.47| < |0.7 - 0.47|), per seed too.
  EXPECT_DOUBLE_EQ(r.points[r.best].friction, 0.3);
  EXPECT_EQ(r.best_per_seed, (std::vector<double>{0.3, 0.3}));
  EXPECT_EQ(r.points[2].invalid_runs, 2);
  EXPECT_TRUE(std::isnan(r.points[2].mean_rmse_kPa));
  ASSERT_EQ(r.invalid.size(), 2u);
  EXPECT_NE(r.invalid[0].find("friction=0.5_seed1: a column"), std::string::npos) << r.invalid[0];
  WriteCalibration(study, QuadraticReference(0.47), options, r);
  const std::string table = ReadFile(dir / "cal" / "calibration.csv");
  EXPECT_NE(table.find("sweep,invalid"), std::string::npos) << table;
}

TEST(Study, ResumesFinishedRunsAndRefusesAnotherStudysFolder) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  Study study(dir / "base.toml", dir / "s", {2, 0, false}, fake.Executor());
  SweepOptions sweep;
  sweep.key = "specimen.size_ratio";
  sweep.values = {"1.1", "1.3", "1.5"};
  const auto first = RunSweep(study, sweep);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_TRUE(first[1].finished);
  EXPECT_NEAR(first[1].peak_kPa, 10.0 * 0.37 * 5.65 * 5.65 / 1.3, 1e-3);
  EXPECT_EQ(fake.calls, 3);
  const auto again = RunSweep(study, sweep);
  EXPECT_EQ(fake.calls, 3);
  EXPECT_TRUE(again[2].skipped);
  WriteSweep(study, sweep, again);
  EXPECT_EQ(ReadFile(dir / "s" / "study.csv").rfind("specimen.size_ratio,seed,peak_kPa,", 0), 0u);
  // The summary's yardstick: the mean over each value's valid runs of the friction angle whose
  // bearing capacity is the peak (the fake writes 30 + 10 x the ratio).
  const std::string summary = ReadFile(dir / "s" / "study_summary.csv");
  EXPECT_NE(summary.find(",peak_friction_angle_mean_deg\n"), std::string::npos) << summary;
  EXPECT_NE(summary.find(",43\n"), std::string::npos) << summary;
  // The size comparison sets each ratio's mean Table 2 force (here the ratio) beside the paper's.
  EXPECT_NE(ReadFile(dir / "s" / "comparison.csv")
                .find("mean normal force,\"size ratio 1.3, strain 5.65 %\",N,0.4883,1.3,"),
            std::string::npos);

  // The same folder with another base configuration: refused, naming the file; --force reruns.
  WriteBase(dir / "base.toml", "local_damping = 0.5\n");
  Study changed(dir / "base.toml", dir / "s", {2, 0, false}, fake.Executor());
  EXPECT_NE(ErrorOf([&] { RunSweep(changed, sweep); }).find("holds another configuration"),
            std::string::npos);
  Study forced(dir / "base.toml", dir / "s", {2, 0, true}, fake.Executor());
  RunSweep(forced, sweep);
  EXPECT_EQ(fake.calls, 6);
  // A key the compression test does not know is refused before any run.
  EXPECT_NE(ErrorOf([&] { study.Spec("material.frction", "0.3", 1); }).find("unknown key"),
            std::string::npos);
}

TEST(Study, SetBaseChangesEveryRunAndIsCheckedAtOnce) {
  TempDir dir;
  WriteBase(dir / "base.toml");
  FakeRuns fake;
  Study study(dir / "base.toml", dir / "s", {1, 0, false}, fake.Executor());
  study.SetBase("specimen.size_ratio", "2");
  const auto runs = study.Execute({study.Spec("material.friction", "0.3", 1)});
  ASSERT_TRUE(runs[0].finished);
  EXPECT_NEAR(runs[0].peak_kPa, 10.0 * 0.3 * 5.65 * 5.65 / 2.0, 1e-3);
  EXPECT_NE(ReadFile(dir / "s" / "configs" / "friction=0.3_seed1.toml")
                .find("with specimen.size_ratio = 2, material.friction = 0.3, seed 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              study.SetBase("material.kn_N_per_m", "-5");
            }).find("material.kn_N_per_m = -5: expected a number > 0"),
            std::string::npos);
  // The refused value is not kept: the next run is made as before.
  EXPECT_TRUE(study.Execute({study.Spec("material.friction", "0.4", 1)})[0].finished);
}

}  // namespace
}  // namespace pebbledem::study
