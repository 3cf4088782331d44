#pragma once
// A clump library as other DEM codes take clump templates, every length in metres, every mass in
// kg, the body frame the library's (the union's centroid, its principal axes), and the mass and
// inertia the union's (exact, never a sum over overlapping spheres):
//
//   csv      template_spheres.csv (clump_id, sphere, x_m, y_m, z_m, radius_m) and
//            template_properties.csv (clump_id, spheres, volume_m3, the principal inertia over
//            density in m^5, and mass_kg and inertia in kg m^2 at the density given)
//   yade     templates.py: TEMPLATES (each clump's spheres, volume and inertia over density) and
//            add_clump(id, position, density), which appends the clump with
//            O.bodies.appendClumped and sets its mass and inertia to the exact ones
//   pfc      templates.p3dat: a PFC3D data file of `clump template create` commands (pebbles,
//            volume, and inertia at unit density, as PFC's templates are), for `program call`
//
// (LIGGGHTS-PUBLIC's templates: pebbledem/liggghts/liggghts.h, WriteTemplates.) PFC is not open,
// so its file is checked by its documented syntax and by the union of its pebbles, not by PFC;
// EDEM is left out (not open, and it takes templates through its own interface).

#include <filesystem>
#include <string>
#include <vector>

#include "pebbledem/clump/clump.h"

namespace pebbledem::clump {

enum class PeerFormat { kCsv, kYade, kPfc };

// Writes the library's templates in `format` into `folder` (created), each file atomically;
// returns the files written. Throws pebbledem::Error for a density that is not positive.
std::vector<std::filesystem::path> WritePeerTemplates(const std::vector<ClumpTemplate>& clumps,
                                                      PeerFormat format,
                                                      double density_kg_m3,
                                                      const std::filesystem::path& folder);

}  // namespace pebbledem::clump
