#include "pebbledem/solver/micro_analysis.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <ostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"

namespace pebbledem::solver {

using Eigen::Vector3d;

namespace {

// The container floor in nx x ny square cells of about `cell_m`; in each, the highest sphere top
// of the spheres (x, y, z, r) whose centre lies in it (-1 where none does). Cell (i, j) is
// top[i * ny + j], centred at ((i + 0.5) L / nx, (j + 0.5) W / ny).
struct SurfaceCells {
  int nx = 1, ny = 1;
  std::vector<double> top;
};

SurfaceCells HighestTops(const std::vector<Eigen::Vector4d>& spheres,
                         double length_m,
                         double width_m,
                         double cell_m) {
  SurfaceCells c;
  c.nx = std::max(1, static_cast<int>(std::round(length_m / cell_m)));
  c.ny = std::max(1, static_cast<int>(std::round(width_m / cell_m)));
  c.top.assign(static_cast<std::size_t>(c.nx * c.ny), -1.0);
  for (const auto& s : spheres) {
    const int i = std::clamp(static_cast<int>(s.x() / length_m * c.nx), 0, c.nx - 1);
    const int j = std::clamp(static_cast<int>(s.y() / width_m * c.ny), 0, c.ny - 1);
    double& t = c.top[static_cast<std::size_t>(i * c.ny + j)];
    t = std::max(t, s.z() + s.w());
  }
  return c;
}

}  // namespace

SurfaceHeight MeasureSurface(const std::vector<Eigen::Vector4d>& spheres,
                             double length_m,
                             double width_m,
                             double cell_m) {
  const SurfaceCells grid = HighestTops(spheres, length_m, width_m, cell_m);
  SurfaceHeight out;
  int cells = 0;
  for (double t : grid.top) {
    if (t < 0.0) continue;
    out.mean_m += t;
    out.max_m = std::max(out.max_m, t);
    ++cells;
  }
  if (cells > 0) out.mean_m /= cells;
  return out;
}

BedVoxels::BedVoxels(const std::vector<Eigen::Vector4d>& spheres,
                     double length_m,
                     double width_m,
                     double height_m) {
  if (spheres.empty() || !(height_m > 0.0)) return;
  double r_min = spheres.front().w();
  for (const auto& s : spheres) r_min = std::min(r_min, s.w());
  const double volume = length_m * width_m * height_m;
  const double h = std::max(0.5 * r_min, std::cbrt(volume / 2e7));
  nx_ = std::max(1, static_cast<int>(std::ceil(length_m / h)));
  ny_ = std::max(1, static_cast<int>(std::ceil(width_m / h)));
  nz_ = std::max(1, static_cast<int>(std::ceil(height_m / h)));
  hx_ = length_m / nx_;
  hy_ = width_m / ny_;
  hz_ = height_m / nz_;
  solid_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, 0);
  for (const auto& s : spheres) {
    const double r = s.w();
    auto range = [&](double c, double step, int n, int& lo, int& hi) {
      lo = std::max(0, static_cast<int>(std::floor((c - r) / step)));
      hi = std::min(n - 1, static_cast<int>(std::floor((c + r) / step)));
    };
    int i0, i1, j0, j1, k0, k1;
    range(s.x(), hx_, nx_, i0, i1);
    range(s.y(), hy_, ny_, j0, j1);
    range(s.z(), hz_, nz_, k0, k1);
    for (int i = i0; i <= i1; ++i) {
      const double dx = (i + 0.5) * hx_ - s.x();
      for (int j = j0; j <= j1; ++j) {
        const double dy = (j + 0.5) * hy_ - s.y();
        for (int k = k0; k <= k1; ++k) {
          const double dz = (k + 0.5) * hz_ - s.z();
          if (dx * dx + dy * dy + dz * dz <= r * r) solid_[Index(i, j, k)] = 1;
        }
      }
    }
  }
}

double BedVoxels::Porosity(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  if (solid_.empty()) return 1.0;
  // The voxels whose centre lies in the box.
  auto first = [](double x, double step) { return static_cast<int>(std::ceil(x / step - 0.5)); };
  auto last = [](double x, double step) { return static_cast<int>(std::floor(x / step - 0.5)); };
  const int i0 = std::max(0, first(lo.x(), hx_)), i1 = std::min(nx_ - 1, last(hi.x(), hx_));
  const int j0 = std::max(0, first(lo.y(), hy_)), j1 = std::min(ny_ - 1, last(hi.y(), hy_));
  const int k0 = std::max(0, first(lo.z(), hz_)), k1 = std::min(nz_ - 1, last(hi.z(), hz_));
  std::size_t filled = 0, total = 0;
  for (int i = i0; i <= i1; ++i) {
    for (int j = j0; j <= j1; ++j) {
      for (int k = k0; k <= k1; ++k) {
        filled += static_cast<std::size_t>(solid_[Index(i, j, k)]);
        ++total;
      }
    }
  }
  return total > 0 ? 1.0 - static_cast<double>(filled) / static_cast<double>(total) : 1.0;
}

double MeasurePorosity(const Scene& scene, double length_m, double width_m, double height_m) {
  const BedVoxels voxels(scene.SpherePositions(), length_m, width_m, height_m);
  return voxels.Porosity({0.0, 0.0, 0.0}, {length_m, width_m, height_m});
}

std::vector<PorositySlice> PorosityProfile(const Scene& scene,
                                           double length_m,
                                           double width_m,
                                           double height_m,
                                           double slice_m,
                                           double wall_margin_m) {
  std::vector<PorositySlice> out;
  const BedVoxels voxels(scene.SpherePositions(), length_m, width_m, height_m);
  const int n = std::max(1, static_cast<int>(std::ceil(height_m / slice_m - 1e-9)));
  for (int k = 0; k < n; ++k) {
    const double z0 = k * slice_m, z1 = std::min(height_m, (k + 1) * slice_m);
    out.push_back({z0,
                   z1,
                   voxels.Porosity({0.0, 0.0, z0}, {length_m, width_m, z1}),
                   voxels.Porosity({wall_margin_m, wall_margin_m, z0},
                                   {length_m - wall_margin_m, width_m - wall_margin_m, z1})});
  }
  return out;
}

void WritePorosityProfileCsv(const std::filesystem::path& file,
                             const std::vector<PorositySlice>& profile) {
  WriteFileAtomically(file, [&profile](std::ostream& out) {
    out << "z_low_mm,z_high_mm,porosity,porosity_away_from_side_walls\n";
    for (const auto& s : profile) {
      out << fmt::format("{:.3f},{:.3f},{:.5f},{:.5f}\n",
                         1e3 * s.z_low_m,
                         1e3 * s.z_high_m,
                         s.porosity,
                         s.porosity_inner);
    }
  });
}

SpecimenReport MeasureSpecimen(const Scene& scene,
                               const CompressionTestOptions& options,
                               double mean_diameter_m,
                               int removed_by_levelling) {
  SpecimenReport r;
  r.clumps = scene.num_clumps();
  r.spheres = scene.num_spheres();
  r.clumps_removed_by_levelling = removed_by_levelling;
  r.mean_diameter_m = mean_diameter_m;
  const std::vector<Eigen::Vector4d> spheres = scene.SpherePositions();
  const double L = options.container_length_m, W = options.container_width_m;
  const SurfaceHeight s = MeasureSurface(spheres, L, W, mean_diameter_m);
  r.surface_mean_m = s.mean_m;
  r.surface_max_m = s.max_m;
  const double top = std::min(options.layer_thickness_m, s.mean_m);
  const BedVoxels voxels(spheres, L, W, top);
  r.porosity_layer = voxels.Porosity({0.0, 0.0, 0.0}, {L, W, top});
  const double d = mean_diameter_m;
  // An interior at least a diameter thick each way: a thinner slice (a 2 mm one, between a
  // diameter above the floor and a diameter below the top, on a layer of 2.1 diameters) holds a
  // part of one pebble layer and gave 0.33 where the layer's was 0.49.
  r.porosity_interior = top >= 3.0 * d && L >= 3.0 * d && W >= 3.0 * d;
  r.porosity =
      r.porosity_interior ? voxels.Porosity({d, d, d}, {L - d, W - d, top - d}) : r.porosity_layer;
  // The surface under the plate: the cells whose centre lies under the footprint.
  {
    const SurfaceCells cells = HighestTops(spheres, L, W, d);
    const int nx = cells.nx, ny = cells.ny;
    double sum = 0.0, sum_sq = 0.0;
    int count = 0;
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        const double x = (i + 0.5) * L / nx, y = (j + 0.5) * W / ny;
        const double t = cells.top[static_cast<std::size_t>(i * ny + j)];
        if (t < 0.0 || std::abs(x - 0.5 * L) > 0.5 * options.plate_length_m ||
            std::abs(y - 0.5 * W) > 0.5 * options.plate_width_m) {
          continue;
        }
        sum += t;
        sum_sq += t * t;
        ++count;
      }
    }
    if (count > 0) {
      r.surface_mean_under_plate_m = sum / count;
      r.surface_std_under_plate_m = std::sqrt(std::max(
          0.0, sum_sq / count - r.surface_mean_under_plate_m * r.surface_mean_under_plate_m));
    }
  }
  const std::vector<ContactRecord> contacts = scene.Contacts();
  std::vector<std::pair<int, int>> pairs;
  double overlap_sum = 0.0;
  int overlap_count = 0;
  for (const auto& c : contacts) {
    if (c.clump_b >= 0)
      pairs.emplace_back(std::min(c.clump_a, c.clump_b), std::max(c.clump_a, c.clump_b));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  r.coordination_number = r.clumps > 0 ? 2.0 * static_cast<double>(pairs.size()) / r.clumps : 0.0;
  for (const auto& c : contacts) {
    overlap_sum += c.overlap_fraction;
    ++overlap_count;
  }
  r.mean_overlap_fraction = overlap_count > 0 ? overlap_sum / overlap_count : 0.0;
  for (int c = 0; c < r.clumps; ++c) r.mass_kg += scene.clump(c).mass_kg;
  r.porosity_bulk = 1.0 - r.mass_kg / (options.density_kg_m3 * L * W * options.layer_thickness_m);
  const double weight = r.mass_kg * std::abs(scene.options().gravity_m_s2.z());
  r.floor_force_over_weight = -scene.wall_load(0).force.z() / weight;
  double walls = 0.0;
  for (int w = 0; w < scene.num_walls(); ++w) walls -= scene.wall_load(w).force.z();
  r.walls_force_over_weight = walls / weight;
  r.max_overlap_fraction = scene.statistics().max_overlap_fraction;
  return r;
}

std::vector<double> WallForcePerClump(const std::vector<ContactRecord>& contacts,
                                      int wall,
                                      int num_clumps) {
  std::vector<double> f(static_cast<std::size_t>(num_clumps), 0.0);
  for (const auto& c : contacts) {
    if (c.clump_b == -1 - wall && c.clump_a >= 0 && c.clump_a < num_clumps) {
      f[static_cast<std::size_t>(c.clump_a)] += c.normal_force;
    }
  }
  return f;
}

double FloorColumnShare(const std::vector<ContactRecord>& contacts,
                        int floor_wall,
                        const std::vector<double>& at_rest,
                        double plate_force_N) {
  if (!(plate_force_N > 0.0)) return 0.0;
  const std::vector<double> now =
      WallForcePerClump(contacts, floor_wall, static_cast<int>(at_rest.size()));
  double rise = 0.0;
  for (std::size_t c = 0; c < now.size(); ++c) rise = std::max(rise, now[c] - at_rest[c]);
  return rise / plate_force_N;
}

int ClumpsOnWall(const std::vector<ContactRecord>& contacts, int wall) {
  std::vector<int> on;
  for (const auto& c : contacts) {
    if (c.clump_b == -1 - wall) on.push_back(c.clump_a);
  }
  std::sort(on.begin(), on.end());
  return static_cast<int>(std::unique(on.begin(), on.end()) - on.begin());
}

ContactForceSummary SummariseContactForces(double strain_percent,
                                           const std::vector<ContactRecord>& contacts) {
  ContactForceSummary s;
  s.strain_percent = strain_percent;
  double ft2 = 0.0, fn2 = 0.0;
  for (const auto& c : contacts) {
    if (c.clump_b < 0) continue;
    s.mean_tangential_N += c.tangential_force;
    s.mean_normal_N += c.normal_force;
    s.mean_resultant_N += c.force_on_a.norm();
    ft2 += c.tangential_force * c.tangential_force;
    fn2 += c.normal_force * c.normal_force;
    ++s.contacts;
  }
  if (s.contacts > 0) {
    s.mean_tangential_N /= s.contacts;
    s.mean_normal_N /= s.contacts;
    s.mean_resultant_N /= s.contacts;
    s.share_tangential_sq = ft2 / (ft2 + fn2);
    s.share_normal_sq = fn2 / (ft2 + fn2);
  }
  return s;
}

ForcePdf NormalisedForcePdf(const std::vector<ContactRecord>& contacts) {
  ForcePdf pdf;
  const int bins = 60;
  pdf.counts.assign(bins, 0);
  double mean = 0.0;
  for (const auto& c : contacts) {
    if (c.clump_b < 0) continue;
    mean += c.force_on_a.norm();
    ++pdf.total;
  }
  mean /= std::max(1, pdf.total);
  // No force to normalise by (contacts that carry none, as in a restart file made by hand: the
  // quotient was 0 / 0, a NaN cast to a bin index): no PDF.
  if (!(mean > 0.0 && std::isfinite(mean))) {
    pdf.total = 0;
    return pdf;
  }
  for (const auto& c : contacts) {
    if (c.clump_b < 0) continue;
    const double x = c.force_on_a.norm() / mean / pdf.bin_width;
    const int bin = x < bins - 1 ? static_cast<int>(x) : bins - 1;
    ++pdf.counts[static_cast<std::size_t>(bin)];
  }
  return pdf;
}

DirectionHistogram ForceDirections(const std::vector<ContactRecord>& contacts, int plane) {
  const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  const int u = axes[plane][0], v = axes[plane][1];
  const int bins = 36;
  DirectionHistogram h;
  h.counts.assign(bins, 0);
  h.force_sum_N.assign(bins, 0.0);
  for (const auto& c : contacts) {
    if (c.clump_b < 0) continue;
    const double fu = c.force_on_a[u], fv = c.force_on_a[v];
    const double magnitude = std::hypot(fu, fv);
    if (magnitude == 0.0) continue;
    for (double sense : {1.0, -1.0}) {
      double angle = std::atan2(sense * fv, sense * fu) * 180.0 / std::numbers::pi;
      if (angle < 0.0) angle += 360.0;
      const int bin = std::min(bins - 1, static_cast<int>(angle / 10.0));
      ++h.counts[static_cast<std::size_t>(bin)];
      h.force_sum_N[static_cast<std::size_t>(bin)] += magnitude;
    }
  }
  return h;
}

void WriteContactsCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "clump_a,clump_b,kind,x_m,y_m,z_m,nx,ny,nz,fx_N,fy_N,fz_N,normal_N,tangential_N\n";
    for (const auto& r : c) {
      out << fmt::format(
          "{},{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},"
          "{:.9g},{:.9g}\n",
          r.clump_a,
          r.clump_b >= 0 ? r.clump_b : -1 - r.clump_b,
          r.clump_b >= 0 ? "clump" : "wall",
          r.point.x(),
          r.point.y(),
          r.point.z(),
          r.normal.x(),
          r.normal.y(),
          r.normal.z(),
          r.force_on_a.x(),
          r.force_on_a.y(),
          r.force_on_a.z(),
          r.normal_force,
          r.tangential_force);
    }
  });
}

void WriteForcePdfCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c) {
  const ForcePdf pdf = NormalisedForcePdf(c);
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "f_over_mean_from,f_over_mean_to,count,probability,probability_density\n";
    for (std::size_t b = 0; b < pdf.counts.size(); ++b) {
      const double p = pdf.total > 0 ? static_cast<double>(pdf.counts[b]) / pdf.total : 0.0;
      const bool last = b + 1 == pdf.counts.size();
      out << fmt::format("{:.1f},{},{},{:.6g},{:.6g}\n",
                         static_cast<double>(b) * pdf.bin_width,
                         last ? std::string("inf")
                              : fmt::format("{:.1f}", static_cast<double>(b + 1) * pdf.bin_width),
                         pdf.counts[b],
                         p,
                         last ? 0.0 : p / pdf.bin_width);
    }
  });
}

void WriteDirectionsCsv(const std::filesystem::path& file, const std::vector<ContactRecord>& c) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "plane,angle_from_deg,angle_to_deg,count,force_sum_N\n";
    const char* names[3] = {"XOY", "XOZ", "YOZ"};
    for (int plane = 0; plane < 3; ++plane) {
      const DirectionHistogram h = ForceDirections(c, plane);
      for (std::size_t b = 0; b < h.counts.size(); ++b) {
        out << fmt::format("{},{},{},{},{:.9g}\n",
                           names[plane],
                           10 * b,
                           10 * (b + 1),
                           h.counts[b],
                           h.force_sum_N[b]);
      }
    }
  });
}

void WriteContactForceTable(const std::filesystem::path& file,
                            const std::vector<ContactForceSummary>& rows) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "strain_percent,mean_tangential_N,mean_normal_N,mean_resultant_N,share_tangential_sq,"
           "share_normal_sq,contacts\n";
    for (const auto& r : rows) {
      out << fmt::format("{:.2f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{}\n",
                         r.strain_percent,
                         r.mean_tangential_N,
                         r.mean_normal_N,
                         r.mean_resultant_N,
                         r.share_tangential_sq,
                         r.share_normal_sq,
                         r.contacts);
    }
  });
}

nlohmann::json ToJson(const ContactForceSummary& s) {
  return {{"strain_percent", s.strain_percent},
          {"mean_tangential_N", s.mean_tangential_N},
          {"mean_normal_N", s.mean_normal_N},
          {"mean_resultant_N", s.mean_resultant_N},
          {"share_tangential_sq", s.share_tangential_sq},
          {"share_normal_sq", s.share_normal_sq},
          {"contacts", s.contacts}};
}

ContactForceSummary ContactForceSummaryFromJson(const nlohmann::json& j) {
  ContactForceSummary s;
  s.strain_percent = j.at("strain_percent");
  s.mean_tangential_N = j.at("mean_tangential_N");
  s.mean_normal_N = j.at("mean_normal_N");
  s.mean_resultant_N = j.at("mean_resultant_N");
  s.share_tangential_sq = j.at("share_tangential_sq");
  s.share_normal_sq = j.at("share_normal_sq");
  s.contacts = j.at("contacts");
  return s;
}

nlohmann::json ToJson(const SpecimenReport& s) {
  return {{"clumps", s.clumps},
          {"spheres", s.spheres},
          {"clumps_removed_by_levelling", s.clumps_removed_by_levelling},
          {"surface_mean_m", s.surface_mean_m},
          {"surface_max_m", s.surface_max_m},
          {"porosity", s.porosity},
          {"porosity_layer", s.porosity_layer},
          {"porosity_interior", s.porosity_interior},
          {"porosity_bulk", s.porosity_bulk},
          {"making_friction", s.making_friction},
          {"making_wall_friction", s.making_wall_friction},
          {"surface_mean_under_plate_m", s.surface_mean_under_plate_m},
          {"surface_std_under_plate_m", s.surface_std_under_plate_m},
          {"lid_peak_pressure_kPa", s.lid_peak_pressure_kPa},
          {"plate_zero_m", s.plate_zero_m},
          {"plate_gap_m", s.plate_gap_m},
          {"coordination_number", s.coordination_number},
          {"mass_kg", s.mass_kg},
          {"floor_force_over_weight", s.floor_force_over_weight},
          {"walls_force_over_weight", s.walls_force_over_weight},
          {"max_overlap_fraction", s.max_overlap_fraction},
          {"mean_overlap_fraction", s.mean_overlap_fraction},
          {"mean_diameter_m", s.mean_diameter_m}};
}

SpecimenReport SpecimenFromJson(const nlohmann::json& j) {
  SpecimenReport s;
  s.clumps = j.at("clumps");
  s.spheres = j.at("spheres");
  s.clumps_removed_by_levelling = j.at("clumps_removed_by_levelling");
  s.surface_mean_m = j.at("surface_mean_m");
  s.surface_max_m = j.at("surface_max_m");
  s.porosity = j.at("porosity");
  s.porosity_layer = j.at("porosity_layer");
  s.porosity_interior = j.value("porosity_interior", true);  // restart files before it had one
  s.porosity_bulk = j.value("porosity_bulk", 0.0);           // ... before these
  s.making_friction = j.value("making_friction", 0.0);
  s.making_wall_friction = j.value("making_wall_friction", 0.0);
  s.surface_mean_under_plate_m = j.at("surface_mean_under_plate_m");
  s.surface_std_under_plate_m = j.at("surface_std_under_plate_m");
  s.lid_peak_pressure_kPa = j.at("lid_peak_pressure_kPa");
  s.plate_zero_m = j.at("plate_zero_m");
  s.plate_gap_m = j.at("plate_gap_m");
  s.coordination_number = j.at("coordination_number");
  s.mass_kg = j.at("mass_kg");
  s.floor_force_over_weight = j.at("floor_force_over_weight");
  s.walls_force_over_weight = j.at("walls_force_over_weight");
  s.max_overlap_fraction = j.at("max_overlap_fraction");
  s.mean_overlap_fraction = j.at("mean_overlap_fraction");
  s.mean_diameter_m = j.at("mean_diameter_m");
  return s;
}

}  // namespace pebbledem::solver
