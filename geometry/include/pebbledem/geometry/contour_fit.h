#pragma once
// The fit of eq. (1) to one half-contour (the upper or lower curve of a view), with Ceres and a
// robust loss so that stray edge points (a speck touching the outline, a notch of shadow) do not
// bend the curve. The fit is linear in the coefficients; it starts from the plain least-squares
// solution and Ceres then minimises the robust cost in the scaled basis (contour_polynomial.h).

#include <string>
#include <string_view>
#include <vector>

#include "pebbledem/core/enum_names.h"
#include "pebbledem/geometry/contour_polynomial.h"

namespace pebbledem::geometry {

enum class FitLoss { kNone, kHuber, kCauchy };
inline constexpr EnumNames<FitLoss, 3> kFitLossNames{
    "fit loss",
    {{{FitLoss::kNone, "none"}, {FitLoss::kHuber, "huber"}, {FitLoss::kCauchy, "cauchy"}}}};
std::string_view ToString(FitLoss loss);           // "none", "huber", "cauchy"
FitLoss FitLossFromString(std::string_view name);  // throws pebbledem::Error

struct ContourFitOptions {
  FitLoss loss = FitLoss::kCauchy;  // Cauchy: an outlier's pull fades with its distance
  double loss_scale_units = 0.5;    // residual (normalised units) where the loss turns robust
  // A half-contour whose fit RMSE exceeds this (normalised units; 1 unit = 1 % of the chord) is
  // flagged: the polynomial does not follow it.
  double max_rmse_units = 2.0;
  int max_iterations = 200;

  void Validate() const;  // throws pebbledem::Error naming the field and bound
};

struct ContourFit {
  ContourPolynomial polynomial;
  double rmse_units = 0.0;         // over every sample
  double inlier_rmse_units = 0.0;  // over samples within 3 loss scales of the curve
  int outliers = 0;                // samples beyond that
  bool follows = true;             // rmse_units <= max_rmse_units
  int iterations = 0;
  std::string termination;  // Ceres's summary line
};

// Fits z(x) at the samples (x in 0..100 units). The end samples need not be zero; eq. (1) is.
// Throws pebbledem::Error for fewer than 8 samples or mismatched sizes.
ContourFit FitContour(const std::vector<double>& x,
                      const std::vector<double>& z,
                      const ContourFitOptions& options);

}  // namespace pebbledem::geometry
