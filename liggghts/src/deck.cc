// The LIGGGHTS input deck of the compression test (liggghts.h).

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"
#include "pebbledem/core/names.h"
#include "pebbledem/liggghts/liggghts.h"
#include "pebbledem/solver/compression_test.h"
#include "pebbledem/solver/contact_law.h"

namespace pebbledem::liggghts {
namespace fs = std::filesystem;

namespace {

// Text from outside (a folder's name) for a '#' comment of the deck: a line break in it would end
// the comment and the rest would run as a LIGGGHTS command (`shell ...`), so every control
// character is shown as '?'.
std::string CommentText(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return out;
}

// The rain's batch interval: a new batch appears this often (simulated seconds).
constexpr double kBatchIntervalS = 0.25;
// A rain batch asks for clumps whose bounding spheres fill this share of the rain region.
constexpr double kBatchVolumeFraction = 0.15;
// Settling is checked this often (simulated seconds).
constexpr double kSettleChunkS = 0.05;

// A closed box of 12 triangles, its bottom face at z = 0, centred on x = y = 0 (ASCII STL).
std::string PlateStl(double length, double width, double thickness) {
  const double a = 0.5 * length, b = 0.5 * width, t = thickness;
  const double p[8][3] = {{-a, -b, 0},
                          {a, -b, 0},
                          {a, b, 0},
                          {-a, b, 0},
                          {-a, -b, t},
                          {a, -b, t},
                          {a, b, t},
                          {-a, b, t}};
  const int faces[12][3] = {{0, 2, 1},
                            {0, 3, 2},
                            {4, 5, 6},
                            {4, 6, 7},
                            {0, 1, 5},
                            {0, 5, 4},
                            {1, 2, 6},
                            {1, 6, 5},
                            {2, 3, 7},
                            {2, 7, 6},
                            {3, 0, 4},
                            {3, 4, 7}};
  std::string stl = "solid plate\n";
  for (const auto& f : faces) {
    stl += "facet normal 0 0 0\n outer loop\n";
    for (int v : f)
      stl += fmt::format("  vertex {:.9g} {:.9g} {:.9g}\n", p[v][0], p[v][1], p[v][2]);
    stl += " endloop\nendfacet\n";
  }
  return stl + "endsolid plate\n";
}

// A 2 x 2 per-type-pair table (type 1: pebbles, type 2: walls and plate).
std::string Pair(double pebble, double wall) {
  return fmt::format("2 {:.9g} {:.9g} {:.9g} {:.9g}", pebble, wall, wall, wall);
}

// The deck's loop that runs `chunk` steps until the kinetic energy per kg is below `limit`, at
// most `max_chunks` times.
std::string SettleLoop(const std::string& name,
                       std::int64_t chunk,
                       std::int64_t max_chunks,
                       double limit) {
  return fmt::format(
      "variable {0} loop {1}\n"
      "label {0}\n"
      "run {2}\n"
      "if \"${{ke_per_kg}} < {3:.6g}\" then \"jump SELF {0}_done\"\n"
      "next {0}\n"
      "jump SELF {0}\n"
      "label {0}_done\n"
      "print \"pebbledem: {0} ended at step $(step) with ${{ke_per_kg}} J/kg\"\n",
      name,
      max_chunks,
      chunk,
      limit);
}

}  // namespace

std::uint64_t NextPrime(std::uint64_t n) {
  for (std::uint64_t c = n + 1;; ++c) {
    bool prime = c >= 2;
    for (std::uint64_t d = 2; prime && d * d <= c; ++d) prime = c % d != 0;
    if (prime) return c;
  }
}

namespace {

// A template's sphere file for `spheres file`: "x y z r" a line, metres, body frame.
std::string SphereFile(const clump::ClumpTemplate& c) {
  std::string spheres;
  for (const clump::Sphere& sp : c.spheres) {
    spheres += fmt::format("{:.12g} {:.12g} {:.12g} {:.12g}\n",
                           sp.center.x(),
                           sp.center.y(),
                           sp.center.z(),
                           sp.radius);
  }
  return spheres;
}

// Template `n` (its multisphere type) at scale `s`, reading `file`, with the union's exact mass
// and principal inertia at density `rho` (LIGGGHTS would estimate them by Monte Carlo).
std::string TemplateFix(const clump::ClumpTemplate& c,
                        int n,
                        std::uint64_t seed,
                        double rho,
                        double s,
                        const std::string& file) {
  const double volume = c.volume_m3 * s * s * s;
  const Eigen::Vector3d inertia = rho * std::pow(s, 5) * c.inertia_over_density_m5;
  // The spheres are in the body frame at the union's centroid along its principal axes, so
  // the inertia tensor is diagonal.
  return fmt::format(
      "# {}: {} spheres, volume {:.6g} m3 (exact, of the union)\n"
      "fix pts{} all particletemplate/multisphere {} atom_type 1 density constant {:.9g} "
      "nspheres {} ntry 100000 spheres file {} scale {:.9g} type {} mass {:.9g} "
      "inertia_tensor {:.9g} 0 0 {:.9g} 0 {:.9g} use_density\n",
      c.id,
      c.spheres.size(),
      volume,
      n,
      seed,
      rho,
      c.spheres.size(),
      file,
      s,
      n,
      rho * volume,
      inertia.x(),
      inertia.y(),
      inertia.z());
}

}  // namespace

std::vector<fs::path> WriteTemplates(const std::vector<clump::ClumpTemplate>& clumps,
                                     double density_kg_m3,
                                     const fs::path& folder) {
  if (!(density_kg_m3 > 0.0) || !std::isfinite(density_kg_m3)) {
    throw Error(fmt::format("--density {}: expected a density in kg/m3 above 0", density_kg_m3));
  }
  if (clumps.empty()) throw Error::BadFile(folder.string(), "no clump to write");
  fs::create_directories(folder);
  std::vector<fs::path> written;
  std::string fixes =
      "# pebbledem clump templates for LIGGGHTS-PUBLIC (pebbledem export --format liggghts):\n"
      "# lengths in metres in each clump's body frame (the union's centroid and principal\n"
      "# axes), masses in kg, the union's exact mass and inertia. `include templates.liggghts`\n"
      "# after the atom style, then insert with `distributiontemplate pdd` (atom_style granular,\n"
      "# fix multisphere, as LIGGGHTS's multisphere examples). Each body's mass, inertia and\n"
      "# template: compute ID all multisphere property masstotal (inertia, clumptype).\n";
  std::string distribution;
  int n = 0;
  for (const clump::ClumpTemplate& c : clumps) {
    CheckSafeId(folder.string(), "clump id", c.id);
    ++n;
    const std::string file = c.id + ".txt";
    WriteTextAtomically(folder / file, SphereFile(c));
    written.push_back(folder / file);
    fixes += TemplateFix(
        c, n, NextPrime(10000 + 100 * static_cast<std::uint64_t>(n)), density_kg_m3, 1.0, file);
    distribution += fmt::format(" pts{} {:.9g}", n, 1.0 / static_cast<double>(clumps.size()));
  }
  fixes += fmt::format("fix pdd all particledistribution/discrete/numberbased {} {}{}\n",
                       NextPrime(10000 + 50),
                       clumps.size(),
                       distribution);
  WriteTextAtomically(folder / "templates.liggghts", fixes);
  written.push_back(folder / "templates.liggghts");
  return written;
}

DeckSummary WriteDeck(const solver::CompressionTestOptions& o,
                      const clump::Library& library,
                      const fs::path& folder) {
  if (o.draw != solver::DrawMode::kUniform) {
    throw Error::BadValue("config",
                          "specimen.draw",
                          std::string(solver::ToString(o.draw)),
                          "\"uniform\": the LIGGGHTS export draws the templates uniformly (a "
                          "size table is not exported yet)");
  }
  if (o.target_porosity > 0.0) {
    throw Error::BadValue("config",
                          "specimen.target_porosity",
                          fmt::format("{}", o.target_porosity),
                          "0 (off): the LIGGGHTS export rains to fill the layer and levels by the "
                          "top (the lid that presses a target's mass in is not exported yet)");
  }
  if (o.levelling != solver::Levelling::kTop) {
    throw Error::BadValue("config",
                          "specimen.levelling",
                          std::string(solver::ToString(o.levelling)),
                          "\"top\": the LIGGGHTS export removes every clump that reaches above "
                          "the layer (the lid is not exported yet)");
  }
  if (o.plate_control != solver::PlateControl::kConstant) {
    throw Error::BadValue("config",
                          "plate.control",
                          std::string(solver::ToString(o.plate_control)),
                          "\"constant\": the LIGGGHTS export moves the plate at "
                          "plate.speed_mm_per_min (the quasi-static plate is not exported yet)");
  }
  if (library.clumps.empty()) throw Error::BadFile(library.folder.string(), "holds no clump");
  fs::create_directories(folder / "templates");
  const double s = o.size_ratio, rho = o.density_kg_m3;
  const double k = std::max(o.kn_N_per_m, o.ks_N_per_m);

  // Templates, their exact masses and the critical step (the embedded solver's bound,
  // RigidBodyStepBound, smallest over the clumps).
  DeckSummary d;
  d.templates = static_cast<int>(library.clumps.size());
  double mean_mass = 0.0, critical = HUGE_VAL, largest_radius = 0.0;
  double smallest_sphere = HUGE_VAL, mean_bounding_volume = 0.0;
  std::string templates;
  std::string distribution;
  std::vector<double> template_mass;
  const std::uint64_t seed_base = 10000 + (o.seed * 7919) % 900000;
  int n = 0;
  for (const clump::ClumpTemplate& c : library.clumps) {
    ++n;
    const double volume = c.volume_m3 * s * s * s;
    const double mass = rho * volume;
    template_mass.push_back(mass);
    const Eigen::Vector3d inertia = rho * std::pow(s, 5) * c.inertia_over_density_m5;
    const double radius = s * c.BoundingRadius();
    largest_radius = std::max(largest_radius, radius);
    mean_bounding_volume += 4.0 / 3.0 * M_PI * radius * radius * radius / d.templates;
    mean_mass += mass / d.templates;
    critical = std::min(
        critical, solver::RigidBodyStepBound(mass, inertia, s * solver::AxisReach(c.spheres), k));
    for (const clump::Sphere& sp : c.spheres)
      smallest_sphere = std::min(smallest_sphere, s * sp.radius);
    const std::string file = fmt::format("templates/{}.txt", c.id);
    WriteTextAtomically(folder / file, SphereFile(c));
    templates +=
        TemplateFix(c, n, NextPrime(seed_base + 100 * static_cast<std::uint64_t>(n)), rho, s, file);
    distribution += fmt::format(" pts{} {:.9g}", n, 1.0 / d.templates);
  }
  const double L = o.container_length_m, W = o.container_width_m, layer = o.layer_thickness_m;
  d.planned_mass_kg =
      o.deposition_overfill * (1.0 - o.deposition_porosity_guess) * rho * L * W * layer;
  d.clumps = static_cast<int>(std::lround(d.planned_mass_kg / mean_mass));
  d.time_step_test_s = o.time_step_fraction * critical;
  d.time_step_deposition_s =
      o.time_step_fraction * critical / std::sqrt(o.deposition_stiffness_factor);

  // Rain: a fixed region above the layer, twice as tall as the embedded rain's (which follows
  // the surface). LIGGGHTS sorts a batch by size and drops what does not fit, so a batch asks for
  // fewer clumps than fit (bounding spheres filling 15 % of the region's volume: under
  // half of what random insertion places there) and the draw stays uniform.
  const double z_lo = layer + o.deposition_gap_m;
  const double z_hi = z_lo + 2.0 * std::max(o.deposition_region_height_m, 1.25 * largest_radius);
  const int per_batch =
      std::max(1,
               static_cast<int>(std::floor(kBatchVolumeFraction * L * W * (z_hi - z_lo) /
                                           mean_bounding_volume)));
  const double z_top = std::max(o.container_height_m, z_hi) + o.plate_thickness_m + 0.01;
  const auto steps = [](double seconds, double dt) {
    return std::max<std::int64_t>(1, std::llround(seconds / dt));
  };
  const std::int64_t batch = steps(kBatchIntervalS, d.time_step_deposition_s);
  const std::int64_t max_batches = 4 * (d.clumps / per_batch + 1) + 10;
  const std::int64_t soft_chunk = steps(kSettleChunkS, d.time_step_deposition_s);
  const std::int64_t test_chunk = steps(kSettleChunkS, d.time_step_test_s);
  const std::int64_t max_chunks =
      std::max<std::int64_t>(1, std::llround(o.settle_max_time_s / kSettleChunkS));

  // The plate.
  const double v = o.plate_speed_mm_per_min / 60.0 / 1000.0;  // m/s
  const double step_length = v * d.time_step_test_s;          // m per step
  const double travel = o.final_strain_percent / 100.0 * layer;
  d.plate_steps = std::llround(travel / step_length);
  d.steps_per_row =
      std::max<std::int64_t>(1, std::llround(o.record_every_percent / 100.0 * layer / step_length));
  for (double c : o.checkpoints_percent) {
    d.checkpoint_steps.push_back(std::llround(c / 100.0 * layer / step_length));
  }

  d.differences = {
      "local damping: LIGGGHTS has none built in; it is emulated per sphere with fix addforce, "
      "F_damp = -alpha |F| sign(v) on each component of each sphere's force, so it acts on "
      "forces only (the embedded solver damps each clump's force and moment)",
      "seeds: LIGGGHTS wants primes above 10000; each is the next prime above 10000 + a number "
      "drawn from the configuration's seed, so the two engines' specimens differ at random",
      "mass properties: each template's mass and principal inertia are given to LIGGGHTS "
      "(keywords mass, inertia_tensor, use_density) from the exact union of spheres, instead of "
      "LIGGGHTS's own Monte Carlo estimate",
      fmt::format("rainfall and levelling: {:.4g} kg of clumps are rained (about {}), {:.3g} times "
                  "what a {:.4g} m layer holds at the configured porosity guess {:.3g}, then every "
                  "clump that reaches above the layer is removed whole (LIGGGHTS cannot delete "
                  "part of a multisphere body: deleting any of its spheres deletes the body, "
                  "which is the embedded solver's levelling by the top); one round of rain (the "
                  "embedded solver rains again while the settled surface is below the layer: "
                  "raise deposition.overfill if the surface comes out low)",
                  d.planned_mass_kg,
                  d.clumps,
                  o.deposition_overfill,
                  layer,
                  o.deposition_porosity_guess),
      fmt::format("rain batches: {} clumps every {} s into a fixed region {:.4g}-{:.4g} m above "
                  "the floor (the embedded solver's region follows the bed's surface)",
                  per_batch,
                  kBatchIntervalS,
                  z_lo,
                  z_hi),
      fmt::format("settling: until the clumps' kinetic energy per kg (over the planned mass) is "
                  "below {:.3g} J/kg, checked every {} s; LIGGGHTS has no unbalanced-force ratio "
                  "(the embedded solver checks both)",
                  o.settle_max_kinetic_energy_J_per_kg,
                  kSettleChunkS),
      "time step: the embedded solver's rule (a fraction of the critical step over the clumps "
      "present); here over every template, so it is no larger than the embedded solver's",
      "the plate starts on the highest sphere top under its footprint, as in the embedded "
      "solver; its force is the mean over each row's steps of the z force on the mesh "
      "(fix mesh/surface/stress)",
      "contact statistics: every sphere-sphere contact between different clumps (LIGGGHTS "
      "excludes a body's own spheres from the neighbour list), from compute pair/gran/local",
      "no VTK pictures of the bed and no restart files are written from a LIGGGHTS run"};

  std::ostringstream in;
  in << "# pebbledem: the open-top box compression test for LIGGGHTS-PUBLIC 3.8\n"
        "# (written by `pebbledem simulate --engine liggghts`; run: mpirun -np N liggghts -in "
        "in.pebbledem)\n#\n# Where this deck differs from pebbledem's embedded solver:\n";
  for (const std::string& line : d.differences) in << "#  - " << line << "\n";
  in << fmt::format(
      "\natom_style granular\natom_modify map array\nboundary f f f\nnewton off\n"
      "communicate single vel yes\nunits si\n"
      "# A box bed is wide and low: split the domain across x and y only, so that every rank\n"
      "# holds a column of the bed from the floor to the plate.\n"
      "processors * * 1\n"
      "region domain block 0 {L:.9g} 0 {W:.9g} -0.001 {top:.9g} units box\n"
      "create_box 2 domain\n"
      "neighbor {skin:.9g} bin\nneigh_modify delay 0\n\n"
      "# Materials: type 1 pebbles, type 2 walls and plate. The linear law (hooke/stiffness) uses\n"
      "# kn, kt and the friction; Young's modulus and Poisson's ratio are required but unused.\n"
      "fix m1 all property/global youngsModulus peratomtype 5e7 5e7\n"
      "fix m2 all property/global poissonsRatio peratomtype 0.3 0.3\n"
      "fix m3 all property/global kn peratomtypepair {kn_soft}\n"
      "fix m4 all property/global kt peratomtypepair {kt_soft}\n"
      "fix m5 all property/global gamman peratomtypepair 2 0 0 0 0\n"
      "fix m6 all property/global gammat peratomtypepair 2 0 0 0 0\n"
      "fix m7 all property/global coefficientFriction peratomtypepair {mu_dep}\n"
      "pair_style gran model hooke/stiffness tangential history\npair_coeff * *\n"
      "timestep {dt_soft:.9g}\n"
      "fix gravity all gravity 9.81 vector 0.0 0.0 -1.0\n"
      "fix floor all wall/gran model hooke/stiffness tangential history primitive type 2 "
      "zplane 0.0\n"
      "fix wall_x0 all wall/gran model hooke/stiffness tangential history primitive type 2 "
      "xplane 0.0\n"
      "fix wall_x1 all wall/gran model hooke/stiffness tangential history primitive type 2 "
      "xplane {L:.9g}\n"
      "fix wall_y0 all wall/gran model hooke/stiffness tangential history primitive type 2 "
      "yplane 0.0\n"
      "fix wall_y1 all wall/gran model hooke/stiffness tangential history primitive type 2 "
      "yplane {W:.9g}\n\n",
      fmt::arg("L", L),
      fmt::arg("W", W),
      fmt::arg("top", z_top),
      fmt::arg("skin", o.skin_fraction * smallest_sphere),
      fmt::arg("kn_soft",
               Pair(o.kn_N_per_m * o.deposition_stiffness_factor,
                    o.kn_N_per_m * o.deposition_stiffness_factor)),
      fmt::arg("kt_soft",
               Pair(o.ks_N_per_m * o.deposition_stiffness_factor,
                    o.ks_N_per_m * o.deposition_stiffness_factor)),
      fmt::arg("mu_dep", Pair(o.deposition_friction, o.deposition_wall_friction)),
      fmt::arg("dt_soft", d.time_step_deposition_s));
  in << "# The clump templates (the library " << CommentText(library.folder.string())
     << "), drawn uniformly.\n"
     << templates
     << fmt::format("fix pdd all particledistribution/discrete/numberbased {} {}{}\n\n",
                    NextPrime(seed_base + 50),
                    d.templates,
                    distribution);
  if (o.local_damping > 0.0) {
    in << fmt::format(
        "# Local damping {0}, emulated per sphere on forces only (LIGGGHTS has none built in).\n"
        "variable damp_x atom -{0:.6g}*abs(fx)*vx/(abs(vx)+1e-30)\n"
        "variable damp_y atom -{0:.6g}*abs(fy)*vy/(abs(vy)+1e-30)\n"
        "variable damp_z atom -{0:.6g}*abs(fz)*vz/(abs(vz)+1e-30)\n"
        "fix local_damping all addforce v_damp_x v_damp_y v_damp_z\n\n",
        o.local_damping);
  }
  in << fmt::format(
      "fix ms all multisphere\n"
      "compute pairs all pair/gran/local pos id force force_normal force_tangential "
      "contactPoint ms_id\n"
      "compute ke_t all ke/multisphere\ncompute ke_r all erotate/multisphere\n"
      "variable ke_per_kg equal (c_ke_t+c_ke_r)/{mass:.9g}\n"
      "variable natoms equal atoms\n"
      "thermo_style custom step atoms c_ke_t c_ke_r v_ke_per_kg\nthermo {thermo}\n\n"
      "# Rain: {mass_target:.6g} kg of clumps (about {n}), {per_batch} at a time every {batch} "
      "steps.\n"
      "region rain block 0 {L:.9g} 0 {W:.9g} {zlo:.9g} {zhi:.9g} units box\n"
      "fix rain all insert/rate/region seed {seed} distributiontemplate pdd mass {mass_target:.9g} "
      "particlerate {rate:.9g} insert_every {batch} overlapcheck yes all_in yes vel constant 0 0 0 "
      "region rain\n"
      "# Until two batches in a row add nothing (the target mass is in).\n"
      "variable idle equal 0\n"
      "variable rain loop {max_batches}\nlabel rain\nvariable before equal ${{natoms}}\n"
      "run {batch}\n"
      "if \"${{natoms}} == ${{before}}\" then \"jump SELF rain_idle\"\n"
      "variable idle equal 0\njump SELF rain_next\n"
      "label rain_idle\nif \"${{idle}} >= 1\" then \"jump SELF rain_done\"\n"
      "variable idle equal 1\n"
      "label rain_next\nnext rain\njump SELF rain\nlabel rain_done\nunfix rain\n\n",
      fmt::arg("mass", d.planned_mass_kg),
      fmt::arg("thermo", std::max<std::int64_t>(1, soft_chunk)),
      fmt::arg("n", d.clumps),
      fmt::arg("per_batch", per_batch),
      fmt::arg("batch", batch),
      fmt::arg("L", L),
      fmt::arg("W", W),
      fmt::arg("zlo", z_lo),
      fmt::arg("zhi", z_hi),
      fmt::arg("seed", NextPrime(seed_base + 20)),
      fmt::arg("rate", per_batch / kBatchIntervalS),
      fmt::arg("mass_target", d.planned_mass_kg),
      fmt::arg("max_batches", max_batches));
  in << "# Settle with the deposition's springs.\n"
     << SettleLoop("settle_soft", soft_chunk, max_chunks, o.settle_max_kinetic_energy_J_per_kg)
     << fmt::format(
            "\n# Level: remove every clump with a sphere reaching above the layer ({:.6g} m); "
            "LIGGGHTS\n# deletes the whole body of a deleted sphere.\n"
            "compute radius all property/atom radius\nvariable top atom z+c_radius\n"
            "compute highest all reduce max v_top\n"
            "thermo_style custom step atoms c_highest\nrun 0\n"
            "variable above atom v_top>{:.9g}\ngroup above variable above\n"
            "delete_atoms group above\n"
            "thermo_style custom step atoms c_ke_t c_ke_r v_ke_per_kg\n",
            layer,
            layer)
     << SettleLoop("settle_levelled", soft_chunk, max_chunks, o.settle_max_kinetic_energy_J_per_kg)
     << fmt::format(
            "\n# The test's springs, step and friction; settle again.\n"
            "unfix m3\nunfix m4\nunfix m7\n"
            "fix m3 all property/global kn peratomtypepair {}\n"
            "fix m4 all property/global kt peratomtypepair {}\n"
            "fix m7 all property/global coefficientFriction peratomtypepair {}\n"
            "timestep {:.9g}\nthermo {}\n",
            Pair(o.kn_N_per_m, o.kn_N_per_m),
            Pair(o.ks_N_per_m, o.ks_N_per_m),
            Pair(o.friction, o.wall_friction),
            d.time_step_test_s,
            test_chunk)
     << SettleLoop("settle_test", test_chunk, max_chunks, o.settle_max_kinetic_energy_J_per_kg);
  const double cx = 0.5 * L, cy = 0.5 * W;
  in << fmt::format(
      "\n# The settled specimen's spheres and clumps (their masses), and the surface under the\n"
      "# plate.\n"
      "dump specimen all custom 1 specimen_spheres.txt id x y z radius\n"
      "compute body_mass all multisphere property masstotal\n"
      "compute body_type all multisphere property clumptype\n"
      "dump specimen_bodies all local 1 specimen_bodies.txt c_body_mass c_body_type\n"
      "run 0\nundump specimen\nundump specimen_bodies\n"
      "# The highest point of the spheres that reach under the plate's footprint (as the\n"
      "# embedded solver: a sphere's top above the footprint's nearest point).\n"
      "variable foot_dx atom (abs(x-{cx:.9g})-{hx:.9g})*(abs(x-{cx:.9g})>{hx:.9g})\n"
      "variable foot_dy atom (abs(y-{cy:.9g})-{hy:.9g})*(abs(y-{cy:.9g})>{hy:.9g})\n"
      "variable foot_dz2 atom c_radius*c_radius-v_foot_dx*v_foot_dx-v_foot_dy*v_foot_dy\n"
      "variable top_z atom (z+sqrt(v_foot_dz2*(v_foot_dz2>0)))*(v_foot_dz2>0)\n"
      "compute surface all reduce max v_top_z\n"
      "thermo_style custom step atoms c_surface\nrun 0\n"
      "variable surface equal c_surface\nvariable z0 equal ${{surface}}\n"
      "print \"pebbledem: plate starts at z = ${{z0}} m\"\n\n"
      "# The plate: from the surface down at {v:.9g} m/s for {steps} steps.\n"
      "reset_timestep 0\n"
      "fix plate all mesh/surface/stress file plate.stl type 2 move {cx:.9g} {cy:.9g} ${{z0}}\n"
      "fix plate_wall all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 "
      "meshes plate\n"
      "fix plate_move all move/mesh mesh plate linear 0.0 0.0 -{v:.9g}\n"
      "fix plate_force all ave/time 1 {row} {row} f_plate[3] file plate_force.txt\n"
      "thermo_style custom step atoms f_plate[3] v_ke_per_kg\nthermo {row10}\n",
      fmt::arg("hx", 0.5 * o.plate_length_m),
      fmt::arg("hy", 0.5 * o.plate_width_m),
      fmt::arg("v", v),
      fmt::arg("steps", d.plate_steps),
      fmt::arg("cx", cx),
      fmt::arg("cy", cy),
      fmt::arg("row", d.steps_per_row),
      fmt::arg("row10", 10 * d.steps_per_row));
  // Each checkpoint: run up to its step, then write the contacts there.
  std::string columns;
  for (int c = 1; c <= 23; ++c) columns += fmt::format(" c_pairs[{}]", c);
  for (std::size_t i = 0; i < d.checkpoint_steps.size(); ++i) {
    const std::string label = solver::StrainLabel(o.checkpoints_percent[i]);
    if (d.checkpoint_steps[i] > 0) in << fmt::format("run {} upto\n", d.checkpoint_steps[i]);
    in << fmt::format(
        "dump contacts_{0} all local 1 contacts_{0}.txt{1}\nrun 0\nundump contacts_{0}\n",
        label,
        columns);
  }
  if (d.checkpoint_steps.empty() || d.checkpoint_steps.back() < d.plate_steps) {
    in << fmt::format("run {} upto\n", d.plate_steps);
  }
  in << "print \"pebbledem: finished\"\n";
  d.deck = folder / "in.pebbledem";
  WriteTextAtomically(folder / "plate.stl",
                      PlateStl(o.plate_length_m, o.plate_width_m, o.plate_thickness_m));
  nlohmann::ordered_json j;
  j["format_version"] = 1;
  j["clumps"] = d.clumps;
  j["planned_mass_kg"] = d.planned_mass_kg;
  j["templates"] = d.templates;
  j["template_mass_kg"] = template_mass;  // by multisphere type, 1 first
  j["time_step_deposition_s"] = d.time_step_deposition_s;
  j["time_step_test_s"] = d.time_step_test_s;
  j["steps_per_row"] = d.steps_per_row;
  j["plate_steps"] = d.plate_steps;
  j["plate_speed_m_s"] = v;
  j["checkpoints_percent"] = o.checkpoints_percent;
  j["checkpoint_steps"] = d.checkpoint_steps;
  j["differences"] = d.differences;
  WriteTextAtomically(folder / "deck.json", j.dump(2) + "\n");
  WriteTextAtomically(d.deck, in.str());  // last: a folder with in.pebbledem is complete
  return d;
}

}  // namespace pebbledem::liggghts
