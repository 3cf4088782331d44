#pragma once
// The contour polynomial of the paper's eq. (1):
//   z(x) = sum_{i=1..7} a_i * x * (x - 100)^i,   x in [0, 100] (normalised units),
// which is zero at both ends of the chord. Powers of (x - 100) reach 1e14, so the coefficients
// are held in the well-conditioned basis t = x / 100:
//   z(t) = sum_{i=1..7} b_i * t * (t - 1)^i,   b_i = a_i * 100^(i + 1),
// and converted to the paper's a_i only for reporting.

#include <array>

namespace pebbledem::geometry {

inline constexpr int kContourOrder = 7;

class ContourPolynomial {
 public:
  ContourPolynomial() = default;
  // From coefficients in the scaled basis t = x / 100.
  static ContourPolynomial FromScaled(const std::array<double, kContourOrder>& b);
  // From the paper's a_1..a_7 of eq. (1).
  static ContourPolynomial FromPaper(const std::array<double, kContourOrder>& a);

  const std::array<double, kContourOrder>& scaled() const { return b_; }
  // The paper's a_1..a_7.
  std::array<double, kContourOrder> Paper() const;

  // z at abscissa x in normalised units (0..100).
  double operator()(double x) const;

 private:
  std::array<double, kContourOrder> b_{};
};

}  // namespace pebbledem::geometry
