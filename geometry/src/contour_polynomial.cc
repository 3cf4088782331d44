#include "pebbledem/geometry/contour_polynomial.h"

#include <cmath>

namespace pebbledem::geometry {

namespace {
// 100^(i + 1) for the coefficient of index i (0-based, so term i + 1 of eq. (1)).
double ScaleOf(int index) {
  return std::pow(100.0, index + 2);
}
}  // namespace

ContourPolynomial ContourPolynomial::FromScaled(const std::array<double, kContourOrder>& b) {
  ContourPolynomial p;
  p.b_ = b;
  return p;
}

ContourPolynomial ContourPolynomial::FromPaper(const std::array<double, kContourOrder>& a) {
  ContourPolynomial p;
  for (int i = 0; i < kContourOrder; ++i)
    p.b_[static_cast<std::size_t>(i)] = a[static_cast<std::size_t>(i)] * ScaleOf(i);
  return p;
}

std::array<double, kContourOrder> ContourPolynomial::Paper() const {
  std::array<double, kContourOrder> a{};
  for (int i = 0; i < kContourOrder; ++i)
    a[static_cast<std::size_t>(i)] = b_[static_cast<std::size_t>(i)] / ScaleOf(i);
  return a;
}

double ContourPolynomial::operator()(double x) const {
  const double t = x / 100.0;
  const double u = t - 1.0;
  // Horner in u: sum_i b_i u^(i+1) = u * (b_0 + u * (b_1 + ...)).
  double acc = 0.0;
  for (int i = kContourOrder - 1; i >= 0; --i) acc = acc * u + b_[static_cast<std::size_t>(i)];
  return t * u * acc;
}

}  // namespace pebbledem::geometry
