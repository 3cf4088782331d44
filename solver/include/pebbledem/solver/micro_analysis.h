#pragma once
// Measurements of a bed and of its contacts for the compression test: the specimen's surface,
// porosity and coordination, the paper's Table 2 (mean contact forces and the shares of the
// squared components), the distribution of normalised contact forces and the contact-force
// direction histograms in the XOY, XOZ and YOZ planes, with their CSV files.

#include <filesystem>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "pebbledem/solver/compression_config.h"
#include "pebbledem/solver/compression_test.h"
#include "pebbledem/solver/scene.h"

namespace pebbledem::solver {

struct SurfaceHeight {
  double mean_m = 0.0;  // mean over the grid cells that hold a sphere
  double max_m = 0.0;
};

// The bed's surface: the container floor divided into square cells of about `cell_m`, in each
// the highest sphere top of the spheres (x, y, z, r) whose centre lies in it.
SurfaceHeight MeasureSurface(const std::vector<Eigen::Vector4d>& spheres,
                             double length_m,
                             double width_m,
                             double cell_m);

// The box [0, L] x [0, W] x [0, height_m] in voxels (about 2e7 at most, no coarser than half the
// smallest radius), each solid if its centre lies in a sphere (x, y, z, r).
class BedVoxels {
 public:
  BedVoxels(const std::vector<Eigen::Vector4d>& spheres,
            double length_m,
            double width_m,
            double height_m);
  // The share of the voxels with their centre in [lo, hi] that are not solid (1 if none).
  double Porosity(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;

 private:
  std::size_t Index(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * static_cast<std::size_t>(ny_) +
            static_cast<std::size_t>(j)) *
               static_cast<std::size_t>(nz_) +
           static_cast<std::size_t>(k);
  }
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double hx_ = 1.0, hy_ = 1.0, hz_ = 1.0;
  std::vector<char> solid_;
};

// Porosity of the box [0, L] x [0, W] x [0, height_m] (BedVoxels).
double MeasurePorosity(const Scene& scene, double length_m, double width_m, double height_m);

// The porosity by height: slices of `slice_m` from the floor to `height_m`, over the whole
// container and away from the side walls by `wall_margin_m`.
struct PorositySlice {
  double z_low_m = 0.0, z_high_m = 0.0;
  double porosity = 0.0;
  double porosity_inner = 0.0;
};
std::vector<PorositySlice> PorosityProfile(const Scene& scene,
                                           double length_m,
                                           double width_m,
                                           double height_m,
                                           double slice_m,
                                           double wall_margin_m);
// porosity_profile.csv: z_low_mm, z_high_mm, porosity, porosity_away_from_side_walls.
void WritePorosityProfileCsv(const std::filesystem::path& file,
                             const std::vector<PorositySlice>& profile);

SpecimenReport MeasureSpecimen(const Scene& scene,
                               const CompressionTestOptions& options,
                               double mean_diameter_m,
                               int removed_by_levelling);

// The normal force of wall `wall` on each of the clumps [0, num_clumps), N.
std::vector<double> WallForcePerClump(const std::vector<ContactRecord>& contacts,
                                      int wall,
                                      int num_clumps);
// A column from plate to floor: the largest rise, over the clumps, of the floor's normal force
// on one clump since `at_rest` (per clump, WallForcePerClump before the plate moved), as a share
// of the plate's force. By statics a single column under the plate carries all of it (1), N
// equal columns 1 / N each; a bed spreads it over many pebbles. 0 if the plate carries nothing.
double FloorColumnShare(const std::vector<ContactRecord>& contacts,
                        int floor_wall,
                        const std::vector<double>& at_rest,
                        double plate_force_N);
// The number of distinct clumps touching wall `wall`.
int ClumpsOnWall(const std::vector<ContactRecord>& contacts, int wall);

// One row of the paper's Table 2, over the sphere-sphere contacts between clumps.
struct ContactForceSummary {
  double strain_percent = 0.0;
  double mean_tangential_N = 0.0;
  double mean_normal_N = 0.0;
  double mean_resultant_N = 0.0;
  double share_tangential_sq = 0.0;  // sum ft^2 / sum f^2
  double share_normal_sq = 0.0;      // sum fn^2 / sum f^2
  int contacts = 0;
};

ContactForceSummary SummariseContactForces(double strain_percent,
                                           const std::vector<ContactRecord>& contacts);

// Histogram of f / <f> (resultant magnitudes of the clump-clump contacts) in bins of 0.1 up to
// 6, the last bin holding everything above.
struct ForcePdf {
  double bin_width = 0.1;
  std::vector<int> counts;
  int total = 0;
};
ForcePdf NormalisedForcePdf(const std::vector<ContactRecord>& contacts);

// Direction of each clump-clump contact force projected on a plane, as an angle from the
// plane's first axis towards its second (XOY: from +X to +Y; XOZ: from +X to +Z; YOZ: from +Y
// to +Z), counted in both senses (the force and its reaction), in 36 bins of 10 degrees.
struct DirectionHistogram {
  std::vector<int> counts;          // per bin
  std::vector<double> force_sum_N;  // projected magnitudes per bin
};
// plane: 0 = XOY, 1 = XOZ, 2 = YOZ.
DirectionHistogram ForceDirections(const std::vector<ContactRecord>& contacts, int plane);

void WriteContactsCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c);
void WriteForcePdfCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c);
void WriteDirectionsCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c);
void WriteContactForceTable(const std::filesystem::path& file,
                            const std::vector<ContactForceSummary>& rows);

nlohmann::json ToJson(const ContactForceSummary& s);
ContactForceSummary ContactForceSummaryFromJson(const nlohmann::json& j);
nlohmann::json ToJson(const SpecimenReport& s);
SpecimenReport SpecimenFromJson(const nlohmann::json& j);

}  // namespace pebbledem::solver
