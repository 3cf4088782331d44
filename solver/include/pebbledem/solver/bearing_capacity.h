#pragma once
// The field's estimate of what a plate on gravel carries, beside which a compression test's
// peak is read: the ultimate bearing capacity of a rigid footing on the surface of a
// cohesionless bed (no surcharge), Vesic's form,
//   q = 0.5 gamma B N_gamma s_gamma,
//   N_gamma = 2 (N_q + 1) tan(phi),  N_q = e^(pi tan(phi)) tan^2(45 + phi / 2),
//   s_gamma = 1 - 0.4 B / L          (0.6 for a square),
// B <= L the footing's sides, gamma the bed's unit weight, phi its friction angle. The formula
// is for a bed deep under the footing; a floor closer than about 2 B raises the capacity, so
// the friction angle read back from a test's pressure is an upper bound.

namespace pebbledem::solver {

// Vesic's N_gamma at friction angle `phi_deg` (degrees, in (0, 90)).
double VesicNGamma(double phi_deg);

// q in Pa for a footing of sides `width_m` <= `length_m` (either order) on a bed of unit weight
// `unit_weight_N_m3`, at friction angle `phi_deg`.
double SurfaceBearingCapacityPa(double phi_deg,
                                double unit_weight_N_m3,
                                double width_m,
                                double length_m);

// The friction angle (degrees) at which that capacity equals `pressure_Pa`, found by bisection
// between 1 and 60 degrees (q rises with phi); 1 or 60 where the pressure is outside their
// capacities, NaN for a pressure that is not positive or a bed or footing with no size.
double FrictionAngleForBearingPressure(double pressure_Pa,
                                       double unit_weight_N_m3,
                                       double width_m,
                                       double length_m);

}  // namespace pebbledem::solver
