#include "pebbledem/clump/peer_templates.h"

#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"

namespace pebbledem::clump {
namespace fs = std::filesystem;

namespace {

// Every number with the digits a double holds: the templates are the library's, not a rounding.
std::string Number(double v) {
  return fmt::format("{:.17g}", v);
}

std::vector<fs::path> WriteCsv(const std::vector<ClumpTemplate>& clumps,
                               double density,
                               const fs::path& folder) {
  std::ostringstream spheres, properties;
  spheres << "clump_id,sphere,x_m,y_m,z_m,radius_m\n";
  properties << "clump_id,spheres,volume_m3,ixx_over_density_m5,iyy_over_density_m5,"
                "izz_over_density_m5,density_kg_m3,mass_kg,ixx_kg_m2,iyy_kg_m2,izz_kg_m2\n";
  for (const ClumpTemplate& c : clumps) {
    for (std::size_t k = 0; k < c.spheres.size(); ++k) {
      const Sphere& s = c.spheres[k];
      spheres << fmt::format("{},{},{},{},{},{}\n",
                             c.id,
                             k,
                             Number(s.center.x()),
                             Number(s.center.y()),
                             Number(s.center.z()),
                             Number(s.radius));
    }
    const Eigen::Vector3d& j = c.inertia_over_density_m5;
    properties << fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n",
                              c.id,
                              c.spheres.size(),
                              Number(c.volume_m3),
                              Number(j.x()),
                              Number(j.y()),
                              Number(j.z()),
                              Number(density),
                              Number(density * c.volume_m3),
                              Number(density * j.x()),
                              Number(density * j.y()),
                              Number(density * j.z()));
  }
  WriteTextAtomically(folder / "template_spheres.csv", spheres.str());
  WriteTextAtomically(folder / "template_properties.csv", properties.str());
  return {folder / "template_spheres.csv", folder / "template_properties.csv"};
}

// Yade's Python: the ids as JSON strings (valid Python literals, whatever they hold), the numbers
// as Python floats.
std::vector<fs::path> WriteYade(const std::vector<ClumpTemplate>& clumps,
                                double density,
                                const fs::path& folder) {
  std::ostringstream py;
  py << "# pebbledem clump templates for Yade (pebbledem export --format yade).\n"
        "# Lengths in metres, in each clump's body frame: the union of its spheres' centroid and\n"
        "# principal axes. volume_m3 and inertia_over_density_m5 are the union's (not a sum over\n"
        "# overlapping spheres); add_clump gives the clump that mass and inertia at the density\n"
        "# asked, in place of Yade's own estimate from its members.\n"
        "#\n"
        "#   exec(open('templates.py').read())\n"
        "#   clump_id = add_clump('"
     << (clumps.empty() ? std::string("ID") : clumps.front().id)
     << "', (0, 0, 0.1), density=" << Number(density)
     << ")\n"
        "\n"
        "TEMPLATES = {\n";
  for (const ClumpTemplate& c : clumps) {
    py << "    " << nlohmann::json(c.id).dump() << ": {\n        \"spheres\": [\n";
    for (const Sphere& s : c.spheres) {
      py << fmt::format("            ({}, {}, {}, {}),\n",
                        Number(s.center.x()),
                        Number(s.center.y()),
                        Number(s.center.z()),
                        Number(s.radius));
    }
    const Eigen::Vector3d& j = c.inertia_over_density_m5;
    py << fmt::format(
        "        ],\n        \"volume_m3\": {},\n        \"inertia_over_density_m5\": ({}, {}, "
        "{}),\n    }},\n",
        Number(c.volume_m3),
        Number(j.x()),
        Number(j.y()),
        Number(j.z()));
  }
  py << "}\n"
        "\n"
        "\n"
        "def add_clump(template_id, position, density="
     << Number(density)
     << ", material=-1):\n"
        "    \"\"\"Appends TEMPLATES[template_id] at `position` (its centroid), in its body "
        "frame,\n"
        "    and returns the clump's body id.\"\"\"\n"
        "    t = TEMPLATES[template_id]\n"
        "    x0, y0, z0 = position\n"
        "    members = [sphere((x0 + x, y0 + y, z0 + z), r, material=material)\n"
        "               for (x, y, z, r) in t[\"spheres\"]]\n"
        "    # discretization: Yade integrates the union of the members on a grid (without it, it\n"
        "    # sums them, overlaps counted twice): its centroid and principal axes are then the\n"
        "    # template's within a few hundredths of a millimetre and a tenth of a degree.\n"
        "    clump_id, _ = O.bodies.appendClumped(members, discretization=15)\n"
        "    state = O.bodies[clump_id].state\n"
        "    state.mass = density * t[\"volume_m3\"]\n"
        "    # Yade turns the clump to its principal axes (the template's, up to their order and\n"
        "    # sense): the exact inertia, diagonal in the template's frame, seen in Yade's.\n"
        "    ixx, iyy, izz = [density * i for i in t[\"inertia_over_density_m5\"]]\n"
        "    rot = state.ori.toRotationMatrix()\n"
        "    local = rot.transpose() * Matrix3(ixx, 0, 0, 0, iyy, 0, 0, 0, izz) * rot\n"
        "    state.inertia = Vector3(local[0, 0], local[1, 1], local[2, 2])\n"
        "    return clump_id\n";
  WriteTextAtomically(folder / "templates.py", py.str());
  return {folder / "templates.py"};
}

// PFC3D's data file (PFC 5 to 9): one `clump template create` a clump, its pebbles as radius then
// centre in the body frame, its volume and its inertia tensor at unit density (PFC's templates
// are at unit density: the inertia over density, m^5), `...` continuing a command on the next
// line, `;` starting a comment. The ids are safe (CheckSafeId), so single quotes hold them.
std::vector<fs::path> WritePfc(const std::vector<ClumpTemplate>& clumps,
                               double density,
                               const fs::path& folder) {
  std::ostringstream dat;
  const std::string example = clumps.empty() ? std::string("ID") : clumps.front().id;
  dat << "; pebbledem clump templates for PFC3D (pebbledem export --format pfc).\n"
         "; Lengths in metres, each clump in its body frame: the union of its pebbles' centroid\n"
         "; and principal axes. volume and inertia are the union's (not a sum over overlapping\n"
         "; pebbles), at unit density as PFC's templates are (export's --density is only in\n"
         "; the example below): give the density when a clump is made from a template, in\n"
         "; PFC 6 or later:\n"
         ";\n"
         ";   program call 'templates.p3dat'\n"
         ";   clump replicate name '"
      << example << "' density " << Number(density)
      << " position-z 0.1\n"
         ";\n"
         "; Each template: name, then pebbles N and N pebbles, each as its radius and its centre\n"
         "; x y z; volume; inertia I11 I22 I33 I12 I13 I23 over density (m^5).\n"
         "\n";
  for (const ClumpTemplate& c : clumps) {
    const Eigen::Vector3d& j = c.inertia_over_density_m5;
    dat << fmt::format(
        "clump template create name '{}' ...\n    pebbles {} ...\n", c.id, c.spheres.size());
    for (const Sphere& s : c.spheres) {
      dat << fmt::format("        {} {} {} {} ...\n",
                         Number(s.radius),
                         Number(s.center.x()),
                         Number(s.center.y()),
                         Number(s.center.z()));
    }
    // inertia: I11 I22 I33 I12 I13 I23; the body frame is the principal one.
    dat << fmt::format("    volume {} ...\n    inertia {} {} {} 0 0 0\n\n",
                       Number(c.volume_m3),
                       Number(j.x()),
                       Number(j.y()),
                       Number(j.z()));
  }
  WriteTextAtomically(folder / "templates.p3dat", dat.str());
  return {folder / "templates.p3dat"};
}

}  // namespace

std::vector<fs::path> WritePeerTemplates(const std::vector<ClumpTemplate>& clumps,
                                         PeerFormat format,
                                         double density_kg_m3,
                                         const fs::path& folder) {
  if (!(density_kg_m3 > 0.0) || !std::isfinite(density_kg_m3)) {
    throw Error(fmt::format("--density {}: expected a density in kg/m3 above 0", density_kg_m3));
  }
  for (const ClumpTemplate& c : clumps) CheckSafeId(folder.string(), "clump id", c.id);
  fs::create_directories(folder);
  switch (format) {
    case PeerFormat::kCsv:
      return WriteCsv(clumps, density_kg_m3, folder);
    case PeerFormat::kYade:
      return WriteYade(clumps, density_kg_m3, folder);
    case PeerFormat::kPfc:
      return WritePfc(clumps, density_kg_m3, folder);
  }
  return {};
}

}  // namespace pebbledem::clump
