// Vesic's bearing capacity of a surface footing (bearing_capacity.h), against the published
// table of its factor and the capacities worked by hand; and the run's lines that print it and
// the plate's first contact.
#include "pebbledem/solver/bearing_capacity.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "pebbledem/solver/compression_test.h"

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

// The console's line: the angle where one was found, and what the peak is where the search's
// ends (1 and 60 degrees) hold it or no load gave none.
TEST(RunSummary, TheBearingCapacityLineSaysTheAngleOrWhyThereIsNone) {
  CompressionTestSummary s;
  s.unit_weight_kN_m3 = 16.8;
  s.bearing_capacity_30_kPa = 17.2;
  s.bearing_capacity_40_kPa = 84.2;
  s.peak_friction_angle_deg = 36.04;
  EXPECT_EQ(BearingCapacityText(s),
            "Vesic's bearing capacity of the plate on this bed (unit weight 16.8 kN/m3): 17.2 kPa "
            "at a friction angle of 30 degrees, 84.2 kPa at 40 (loose to dense rounded gravel); "
            "the peak is the capacity at 36.0 degrees");
  s.peak_friction_angle_deg = 60.0;
  EXPECT_NE(BearingCapacityText(s).find("the peak is more than 60 degrees'"), std::string::npos);
  s.peak_friction_angle_deg = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(BearingCapacityText(s).find("the plate carried no load"), std::string::npos);
}

// The plate starts on the highest sphere under it, so a first contact within a step's travel of
// its zero is said to be at it (the console printed "0.00 mm" beside the report's 2.1e-05).
TEST(RunSummary, AFirstContactAtThePlatesZeroIsSaidSo) {
  EXPECT_EQ(FirstContactText(2.1e-5),
            "the first contact came at the plate's zero (2.1e-05 mm below it)");
  EXPECT_EQ(FirstContactText(-1.0), "the plate touched no pebble");
}

}  // namespace
}  // namespace pebbledem::solver
