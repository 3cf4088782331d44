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

// Porosity of the box [0, L] x [0, W] x [0, height_m]: the share of voxels (about 2e7 at most,
// no coarser than half the smallest radius) whose centre lies in no sphere.
double MeasurePorosity(const Scene& scene, double length_m, double width_m, double height_m);

SpecimenReport MeasureSpecimen(const Scene& scene,
                               const CompressionTestOptions& options,
                               double mean_diameter_m,
                               int removed_by_levelling);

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
