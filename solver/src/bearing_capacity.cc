// Vesic's bearing capacity of a surface footing on cohesionless gravel (bearing_capacity.h).

#include "pebbledem/solver/bearing_capacity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace pebbledem::solver {
namespace {

double Radians(double degrees) {
  return degrees * std::numbers::pi / 180.0;
}

}  // namespace

double VesicNGamma(double phi_deg) {
  const double t = std::tan(Radians(phi_deg));
  const double nq =
      std::exp(std::numbers::pi * t) * std::pow(std::tan(Radians(45.0 + 0.5 * phi_deg)), 2);
  return 2.0 * (nq + 1.0) * t;
}

double SurfaceBearingCapacityPa(double phi_deg,
                                double unit_weight_N_m3,
                                double width_m,
                                double length_m) {
  const double b = std::min(width_m, length_m);
  const double l = std::max(width_m, length_m);
  const double shape = 1.0 - 0.4 * b / l;
  return 0.5 * unit_weight_N_m3 * b * VesicNGamma(phi_deg) * shape;
}

double FrictionAngleForBearingPressure(double pressure_Pa,
                                       double unit_weight_N_m3,
                                       double width_m,
                                       double length_m) {
  if (!(pressure_Pa > 0.0) || !(unit_weight_N_m3 > 0.0) || !(std::min(width_m, length_m) > 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double lo = 1.0, hi = 60.0;
  const auto q = [&](double phi) {
    return SurfaceBearingCapacityPa(phi, unit_weight_N_m3, width_m, length_m);
  };
  if (pressure_Pa <= q(lo)) return lo;
  if (pressure_Pa >= q(hi)) return hi;
  for (int k = 0; k < 60; ++k) {  // 59 degrees / 2^60: far below a double's resolution of phi
    const double mid = 0.5 * (lo + hi);
    (q(mid) < pressure_Pa ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace pebbledem::solver
