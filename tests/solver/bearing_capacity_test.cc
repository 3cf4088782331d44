// Vesic's bearing capacity of a surface footing (bearing_capacity.h), against the published
// table of its factor and the capacities worked by hand.
#include "pebbledem/solver/bearing_capacity.h"

#include <cmath>

#include <gtest/gtest.h>

namespace pebbledem::solver {
namespace {

// Vesic's N_gamma as tabulated in the foundation-engineering textbooks (Das, Principles of
// Foundation Engineering, table of bearing capacity factors), given to two decimals.
TEST(BearingCapacity, NGammaIsVesicsTable) {
  EXPECT_NEAR(VesicNGamma(20.0), 5.39, 0.01);
  EXPECT_NEAR(VesicNGamma(25.0), 10.88, 0.01);
  EXPECT_NEAR(VesicNGamma(30.0), 22.40, 0.01);
  EXPECT_NEAR(VesicNGamma(35.0), 48.03, 0.01);
  EXPECT_NEAR(VesicNGamma(40.0), 109.41, 0.01);
}

// A square plate of 0.1 m on gravel of 16.2 kN/m3 at 30 degrees: 0.5 x 16200 x 0.1 x 22.40 x
// 0.6 = 10,886 Pa; a 0.1 x 0.2 m plate has s_gamma 0.8, either side first.
TEST(BearingCapacity, TheCapacityOfSquareAndRectangularPlatesByHand) {
  EXPECT_NEAR(SurfaceBearingCapacityPa(30.0, 16200.0, 0.1, 0.1), 10886.0, 5.0);
  EXPECT_NEAR(SurfaceBearingCapacityPa(30.0, 16200.0, 0.2, 0.1), 10886.0 / 0.6 * 0.8, 7.0);
  EXPECT_NEAR(SurfaceBearingCapacityPa(30.0, 16200.0, 0.1, 0.2), 10886.0 / 0.6 * 0.8, 7.0);
}

// The angle read back from a pressure is the one whose capacity it is (the table's 35 degrees:
// 0.5 x 16200 x 0.1 x 48.03 x 0.6 = 23,343 Pa), clamped at 1 and 60 degrees, and undefined for
// no pressure.
TEST(BearingCapacity, TheFrictionAngleOfAPressure) {
  EXPECT_NEAR(FrictionAngleForBearingPressure(23343.0, 16200.0, 0.1, 0.1), 35.0, 0.01);
  EXPECT_NEAR(FrictionAngleForBearingPressure(10886.0, 16200.0, 0.1, 0.1), 30.0, 0.01);
  EXPECT_EQ(FrictionAngleForBearingPressure(1e-6, 16200.0, 0.1, 0.1), 1.0);
  EXPECT_EQ(FrictionAngleForBearingPressure(1e12, 16200.0, 0.1, 0.1), 60.0);
  EXPECT_TRUE(std::isnan(FrictionAngleForBearingPressure(0.0, 16200.0, 0.1, 0.1)));
  EXPECT_TRUE(std::isnan(FrictionAngleForBearingPressure(1e4, 16200.0, 0.0, 0.1)));
}

}  // namespace
}  // namespace pebbledem::solver
