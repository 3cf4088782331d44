#include "pebbledem/geometry/contour_polynomial.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pebbledem::geometry {
namespace {

// Eq. (1) evaluated term by term in long double, as printed in the paper.
long double PaperForm(const std::array<double, kContourOrder>& a, long double x) {
  long double z = 0.0L;
  for (int i = 1; i <= kContourOrder; ++i) {
    z += static_cast<long double>(a[static_cast<std::size_t>(i - 1)]) * x * std::pow(x - 100.0L, i);
  }
  return z;
}

TEST(ContourPolynomial, ScaledBasisEvaluatesEquationOne) {
  // Coefficients of the size eq. (1) produces for a contour about 30 units high.
  const std::array<double, kContourOrder> a = {
      -1.2e-2, 3.0e-5, 1.0e-6, -2.0e-8, 1.5e-10, 4.0e-13, -1.0e-15};
  const ContourPolynomial p = ContourPolynomial::FromPaper(a);
  for (double x = 0.0; x <= 100.0; x += 2.5) {
    const double expected = static_cast<double>(PaperForm(a, static_cast<long double>(x)));
    EXPECT_NEAR(p(x), expected, 1e-9 * (1.0 + std::abs(expected))) << "x = " << x;
  }
}

TEST(ContourPolynomial, PaperCoefficientsRoundTrip) {
  const std::array<double, kContourOrder> b = {-120.0, 30.0, 10.0, -2.0, 1.5, 0.4, -0.1};
  const ContourPolynomial p = ContourPolynomial::FromScaled(b);
  const ContourPolynomial q = ContourPolynomial::FromPaper(p.Paper());
  for (int i = 0; i < kContourOrder; ++i) {
    EXPECT_NEAR(q.scaled()[static_cast<std::size_t>(i)],
                b[static_cast<std::size_t>(i)],
                1e-12 * std::abs(b[static_cast<std::size_t>(i)]));
  }
  // b_1 = a_1 * 100^2.
  EXPECT_NEAR(p.Paper()[0], -120.0 / 1e4, 1e-15);
}

TEST(ContourPolynomial, IsZeroAtBothEndsOfTheChord) {
  const ContourPolynomial p = ContourPolynomial::FromScaled({5, 4, 3, 2, 1, 0.5, 0.25});
  EXPECT_EQ(p(0.0), 0.0);
  EXPECT_EQ(p(100.0), 0.0);
}

TEST(ContourPolynomial, FirstTermAloneIsAParabola) {
  // b_1 t (t - 1) with b_1 = -4h peaks at h at the middle of the chord.
  const double h = 25.0;
  const ContourPolynomial p = ContourPolynomial::FromScaled({-4.0 * h, 0, 0, 0, 0, 0, 0});
  EXPECT_NEAR(p(50.0), h, 1e-12);
  EXPECT_NEAR(p(25.0), 0.75 * h, 1e-12);
}

}  // namespace
}  // namespace pebbledem::geometry
