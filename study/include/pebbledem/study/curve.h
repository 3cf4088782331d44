#pragma once
// Pressure-strain curves, the paper's eq. (5) polynomial, and the RMSE between two curves that
// the calibration minimises.
//
// The RMSE is the root mean square difference of the two curves sampled on a uniform strain grid
// of step 0.01 % over their common range, both ends included. This is the definition that gives
// the paper's 3.37 and 3.43 kPa from its Table 1 polynomials (reference/paper.md): coarser grids
// do not (0.1 % steps, 57 points, give 3.36 and 3.45), and 0.01 % is the compression test's own
// record resolution.

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pebbledem::study {

// A curve tabulated at increasing strains, read between them by linear interpolation.
struct Curve {
  std::vector<double> strain_percent;
  std::vector<double> pressure_kPa;

  double MinStrain() const { return strain_percent.front(); }
  double MaxStrain() const { return strain_percent.back(); }
  double Peak() const;                     // the largest pressure
  double At(double strain_percent) const;  // linear; clamped to the ends
};

// Eq. (5): y = a1 x^5 + a2 x^4 + a3 x^3 + a4 x^2 + a5 x + a6, x strain in %, y pressure in kPa.
struct Polynomial5 {
  std::array<double, 6> a{};  // a1 .. a6, as in the paper's Table 1
  double operator()(double strain_percent) const;
};

// The least-squares eq. (5) fit of a curve (every tabulated point weighted equally), as the
// paper fits its curves for Table 1. Throws pebbledem::Error if the curve has fewer than 6
// points.
Polynomial5 FitPolynomial5(const Curve& curve);

// A reference curve for the calibration: tabulated, or an eq. (5) polynomial over a range.
struct ReferenceCurve {
  std::string name;  // "paper-laboratory", or the file it came from
  std::function<double(double)> pressure_kPa;
  double min_strain_percent = 0.0;
  double max_strain_percent = 5.65;
  Polynomial5 polynomial;  // the given one, or the eq. (5) fit of a tabulated curve
};

// The paper's laboratory curve, Table 1 "test", over 0 - 5.65 %.
ReferenceCurve PaperLaboratoryReference();
// The paper's two simulated curves of Table 1 (1 or 2), over 0 - 5.65 %.
ReferenceCurve PaperSimulationReference(int which);

// `spec` is "paper" (the laboratory curve), a CSV file with strain and pressure columns (the
// header names them: `strain_percent` and `pressure_kPa`, or any header with "strain" and
// "pressure" in it), or a TOML file with `coefficients = [a1, .., a6]` and optional
// `min_strain_percent`, `max_strain_percent`. Throws pebbledem::Error naming the file and what
// is wrong.
ReferenceCurve LoadReference(std::string_view spec);

// A CSV file of numbers with a header row: columns by name; an empty cell reads as NaN.
struct NumericTable {
  std::string source;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  // The cells of the columns read as words (ReadNumericCsv's text_columns), by column index.
  std::vector<std::pair<std::size_t, std::vector<std::string>>> words;
  // The index of `name`; throws pebbledem::Error naming the file if there is none.
  std::size_t Column(std::string_view name) const;
  std::vector<double> Values(std::string_view name) const;
  // A column of words, one per row; empty if the file has no such column.
  std::vector<std::string> Words(std::string_view name) const;
};
// `text_columns`: columns of words (an id), read as NaN among the numbers and kept as words.
NumericTable ReadNumericCsv(const std::filesystem::path& file,
                            const std::vector<std::string>& text_columns = {});

// A run folder's pressure_strain.csv as a curve.
Curve ReadPressureStrain(const std::filesystem::path& run_folder);

// The uniform-grid RMSE above, of f - g over [lo, hi] with the given step. Throws
// pebbledem::Error if the range is empty.
double Rmse(const std::function<double(double)>& f,
            const std::function<double(double)>& g,
            double lo_percent,
            double hi_percent,
            double step_percent = 0.01);
// A simulated curve against a reference, over their common range.
double Rmse(const Curve& simulated, const ReferenceCurve& reference, double step_percent = 0.01);

}  // namespace pebbledem::study
