// The eq. (1) fit: exact recovery of known coefficients from sampled curves, and robustness to
// edge outliers that plain least squares does not have (issue 4's acceptance).
#include "pebbledem/geometry/contour_fit.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "../test_support.h"

namespace pebbledem::geometry {
namespace {

// A pebble-like upper curve: z(x) = 22 sqrt-ish dome, written in the paper's form.
ContourPolynomial KnownCurve() {
  return ContourPolynomial::FromScaled({-95.0, 40.0, -28.0, 15.0, -9.0, 4.0, -1.5});
}

std::vector<double> Abscissae(int n) {
  std::vector<double> x(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) x[static_cast<std::size_t>(k)] = 100.0 * k / (n - 1);
  return x;
}

double CurveRmsDifference(const ContourPolynomial& a, const ContourPolynomial& b) {
  double sum = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    const double d = a(k / 10.0) - b(k / 10.0);
    sum += d * d;
  }
  return std::sqrt(sum / 1001.0);
}

double CurveRms(const ContourPolynomial& a) {
  return CurveRmsDifference(a, ContourPolynomial{});
}

TEST(ContourFit, RecoversKnownCoefficients) {
  const ContourPolynomial truth = KnownCurve();
  const auto x = Abscissae(201);
  std::vector<double> z;
  for (double xi : x) z.push_back(truth(xi));
  for (FitLoss loss : {FitLoss::kNone, FitLoss::kHuber, FitLoss::kCauchy}) {
    SCOPED_TRACE(std::string(ToString(loss)));
    ContourFitOptions options;
    options.loss = loss;
    const ContourFit fit = FitContour(x, z, options);
    const auto a_fit = fit.polynomial.Paper();
    const auto a_true = truth.Paper();
    for (std::size_t i = 0; i < a_true.size(); ++i) {
      EXPECT_NEAR(a_fit[i], a_true[i], 1e-8 * std::abs(a_true[i])) << "a_" << i + 1;
    }
    EXPECT_LT(fit.rmse_units, 1e-9);
    EXPECT_TRUE(fit.follows);
    EXPECT_EQ(fit.outliers, 0);
  }
}

// 5 % of the samples pushed 3-8 units off the curve (specks and shadow notches on the outline,
// all on one side, as they are), on top of 0.1-unit edge noise.
TEST(ContourFit, RobustLossIgnoresEdgeOutliersThatBendLeastSquares) {
  const ContourPolynomial truth = KnownCurve();
  const auto x = Abscissae(201);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<double> clean, dirty;
  for (double xi : x) clean.push_back(truth(xi) + noise(rng));
  dirty = clean;
  for (std::size_t k = 7; k < dirty.size(); k += 20) {
    dirty[k] += 3.0 + 5.0 * static_cast<double>(k % 3) / 2.0;
  }
  ContourFitOptions robust;
  ContourFitOptions plain;
  plain.loss = FitLoss::kNone;
  const ContourFit clean_fit = FitContour(x, clean, robust);
  const ContourFit robust_fit = FitContour(x, dirty, robust);
  const ContourFit plain_fit = FitContour(x, dirty, plain);
  const double scale = CurveRms(clean_fit.polynomial);
  EXPECT_LT(CurveRmsDifference(robust_fit.polynomial, clean_fit.polynomial), 0.01 * scale);
  EXPECT_GT(CurveRmsDifference(plain_fit.polynomial, clean_fit.polynomial), 0.01 * scale);
  EXPECT_EQ(robust_fit.outliers, 10);
  EXPECT_NEAR(robust_fit.inlier_rmse_units, 0.1, 0.02);
}

TEST(ContourFit, FlagsACurveThePolynomialCannotFollow) {
  // A step: no seventh-order polynomial through both ends follows it.
  const auto x = Abscissae(201);
  std::vector<double> z;
  for (double xi : x) z.push_back(xi > 5 && xi < 95 ? (xi < 50 ? 10.0 : 30.0) : 0.0);
  const ContourFit fit = FitContour(x, z, ContourFitOptions{});
  EXPECT_FALSE(fit.follows);
  EXPECT_GT(fit.rmse_units, 1.0);
}

TEST(ContourFit, BadInputIsNamed) {
  EXPECT_NE(testing::ErrorOf([] {
              FitContour({1, 2}, {1, 2}, ContourFitOptions{});
            }).find("at least 8"),
            std::string::npos);
  ContourFitOptions o;
  o.loss_scale_units = 0.0;
  EXPECT_NE(testing::ErrorOf([&] { o.Validate(); }).find("loss_scale_units = 0"),
            std::string::npos);
  EXPECT_NE(testing::ErrorOf([] { FitLossFromString("l1"); }).find("\"l1\""), std::string::npos);
  EXPECT_EQ(FitLossFromString("huber"), FitLoss::kHuber);
}

}  // namespace
}  // namespace pebbledem::geometry
