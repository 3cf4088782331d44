// Restart files: the whole scene as raw binary, read back to the same bits.

#include <cmath>
#include <cstring>
#include <fstream>
#include <ostream>
#include <type_traits>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/solver/contact_law.h"
#include "rigid_rotation.h"
#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using internal::MaxCentreOffset;
using internal::Template;
using internal::Wall;
using internal::WallKind;

namespace {

constexpr char kCheckpointMagic[16] = "PEBBLEDEM-SCENE";
// 2: also the last step's contact forces, wall loads and statistics, so that what a caller
// reads of the scene before its next step (Contacts(), wall_load(), statistics()) is as written.
constexpr std::uint32_t kCheckpointVersion = 3;

// Raw little-endian values: a checkpoint is read back on the machine that wrote it (or one
// like it) and must give the same bits, which text could not promise as cheaply.
class BinaryWriter {
 public:
  explicit BinaryWriter(std::ostream& out) : out_(out) {}
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void Put(const Vector3d& v) {
    for (int i = 0; i < 3; ++i) Put(v[i]);
  }
  void Put(const internal::ContactLaw& law) {
    Put(law.kn);
    Put(law.ks);
    Put(law.friction);
    Put(law.normal_damping_ratio);
    Put(law.shear_damping_ratio);
  }

 private:
  std::ostream& out_;
};

class BinaryReader {
 public:
  BinaryReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    in_.read(reinterpret_cast<char*>(&value), sizeof(T));
    if (!in_) throw Error(fmt::format("{}: truncated: the checkpoint ends early", name_));
    return value;
  }
  Vector3d GetVector() {
    Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = Get<double>();
    return v;
  }
  // The state's numbers are finite, its sizes and masses > 0: a file damaged or made by hand
  // (the CRC-32 in driver.json checks only that the bytes are the ones written) is refused here,
  // before a NaN becomes a cell index of the neighbour grid or a zero volume an infinite
  // inverse mass.
  double GetFinite(std::string_view what) {
    const double v = Get<double>();
    if (!std::isfinite(v)) Refuse(what, v, "a finite number");
    return v;
  }
  double GetPositive(std::string_view what) {
    const double v = Get<double>();
    if (!(std::isfinite(v) && v > 0.0)) Refuse(what, v, "a finite number > 0");
    return v;
  }
  Vector3d GetFiniteVector(std::string_view what) {
    Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = GetFinite(what);
    return v;
  }
  internal::ContactLaw GetLaw() {
    internal::ContactLaw law;
    law.kn = GetPositive("kn");
    law.ks = GetPositive("ks");
    law.friction = GetFinite("friction");
    law.normal_damping_ratio = GetFinite("normal damping ratio");
    law.shear_damping_ratio = GetFinite("shear damping ratio");
    return law;
  }
  [[noreturn]] void Refuse(std::string_view what, double v, std::string_view expected) const {
    throw Error(
        fmt::format("{}: {} = {}: expected {}; the file is damaged", name_, what, v, expected));
  }
  // A count, checked against a bound so a damaged file cannot ask for terabytes.
  std::size_t GetCount(std::string_view what, std::uint64_t max) {
    const auto n = Get<std::uint64_t>();
    if (n > max) {
      throw Error(fmt::format(
          "{}: {} = {}: expected at most {}; the file is damaged", name_, what, n, max));
    }
    return static_cast<std::size_t>(n);
  }
  // A string of at most `max` bytes, stored as its length and its bytes.
  std::string GetString(std::string_view what, std::uint64_t max) {
    std::string text(GetCount(what, max), '\0');
    in_.read(text.data(), static_cast<std::streamsize>(text.size()));
    if (!in_) throw Error(fmt::format("{}: truncated: the checkpoint ends early", name_));
    return text;
  }
  const std::string& name() const { return name_; }

 private:
  std::istream& in_;
  std::string name_;
};

}  // namespace

void Scene::WriteCheckpoint(const std::filesystem::path& file) const {
  const Impl& m = *impl_;
  WriteFileAtomically(file, [&m](std::ostream& out) {
    BinaryWriter w(out);
    out.write(kCheckpointMagic, sizeof(kCheckpointMagic));
    w.Put(kCheckpointVersion);
    w.Put(m.options.density_kg_m3);
    w.Put(m.law);
    w.Put(m.dt);
    w.Put(m.time);
    w.Put(m.steps);
    const EnergyReport& e = m.energy;
    for (double x : {e.kinetic_translational,
                     e.kinetic_rotational,
                     e.gravitational,
                     e.elastic,
                     e.dissipated_friction,
                     e.dissipated_local_damping,
                     e.dissipated_viscous,
                     e.work_by_walls}) {
      w.Put(x);
    }
    w.Put(static_cast<std::uint64_t>(m.templates.size()));
    for (const Template& t : m.templates) {
      w.Put(static_cast<std::uint64_t>(t.id.size()));
      out.write(t.id.data(), static_cast<std::streamsize>(t.id.size()));
      w.Put(static_cast<std::uint64_t>(t.sphere_count));
      w.Put(t.volume_m3);
      w.Put(t.inertia_over_density);
      w.Put(t.bounding_radius);
      for (int k = 0; k < t.sphere_count; ++k) {
        w.Put(m.template_offset[static_cast<std::size_t>(t.sphere_begin + k)]);
        w.Put(m.template_radius[static_cast<std::size_t>(t.sphere_begin + k)]);
      }
    }
    w.Put(static_cast<std::uint64_t>(m.c_pos.size()));
    for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
      w.Put(static_cast<std::int32_t>(m.c_template[c]));
      w.Put(m.c_scale[c]);
      w.Put(m.c_pos[c]);
      w.Put(m.c_vel[c]);
      w.Put(m.c_ang_mom[c]);
      for (double x : {m.c_q[c].w(), m.c_q[c].x(), m.c_q[c].y(), m.c_q[c].z()}) w.Put(x);
    }
    w.Put(static_cast<std::uint64_t>(m.walls.size()));
    for (const Wall& wall : m.walls) {
      w.Put(static_cast<std::uint8_t>(wall.kind));
      w.Put(wall.point);
      w.Put(wall.normal);
      w.Put(wall.half);
      w.Put(wall.velocity);
      w.Put(wall.law);
      w.Put(wall.load.force);
      w.Put(wall.load.moment);
      w.Put(static_cast<std::int32_t>(wall.load.contacts));
    }
    // The shear history: every pair that was in contact at the last step.
    std::uint64_t in_contact = 0;
    for (double f : m.p_overlap_fraction) in_contact += f != 0.0 ? 1 : 0;
    w.Put(in_contact);
    for (std::size_t k = 0; k < m.p_a.size(); ++k) {
      if (m.p_overlap_fraction[k] == 0.0) continue;
      w.Put(static_cast<std::int32_t>(m.p_a[k]));
      w.Put(static_cast<std::int32_t>(m.p_b[k]));
      w.Put(m.p_shear[k]);
      w.Put(m.p_overlap_fraction[k]);
      const bool forces = m.p_out.size() == m.p_a.size();
      w.Put(forces ? m.p_out[k].force : Vector3d::Zero());
      w.Put(forces ? m.p_out[k].point : Vector3d::Zero());
    }
    w.Put(static_cast<std::int32_t>(m.stats.active_contacts));
    w.Put(m.stats.max_overlap_fraction);
    w.Put(m.stats.mean_unbalanced_force_N);
    w.Put(m.stats.mean_contact_force_N);
    out.write("END", 4);
  });
}

Scene Scene::ReadCheckpoint(const std::filesystem::path& file, const SceneOptions& options) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open the checkpoint", file.string()));
  BinaryReader r(in, file.string());
  char magic[sizeof(kCheckpointMagic)];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kCheckpointMagic, sizeof(magic)) != 0) {
    throw Error(fmt::format("{}: not a pebbledem scene checkpoint", file.string()));
  }
  const auto version = r.Get<std::uint32_t>();
  if (version != kCheckpointVersion) {
    throw Error::BadValue(file.string(),
                          "format_version",
                          fmt::format("{}", version),
                          fmt::format("{}", kCheckpointVersion));
  }
  const auto density = r.Get<double>();
  if (density != options.density_kg_m3) {
    throw Error::BadValue(file.string(),
                          "density_kg_m3",
                          fmt::format("{}", density),
                          fmt::format("the run's density, {}", options.density_kg_m3));
  }
  Scene scene(options);
  Impl& m = *scene.impl_;
  m.law = r.GetLaw();
  m.options.contact.kn_N_per_m = m.law.kn;
  m.options.contact.ks_N_per_m = m.law.ks;
  m.dt = r.GetFinite("time step");  // 0 before the first is set
  if (m.dt < 0.0) r.Refuse("time step", m.dt, "a number >= 0");
  const double time = r.GetFinite("time");
  const auto steps = r.Get<std::int64_t>();
  EnergyReport e;
  for (double* x : {&e.kinetic_translational,
                    &e.kinetic_rotational,
                    &e.gravitational,
                    &e.elastic,
                    &e.dissipated_friction,
                    &e.dissipated_local_damping,
                    &e.dissipated_viscous,
                    &e.work_by_walls}) {
    *x = r.Get<double>();
  }
  constexpr std::uint64_t kMaxItems = 1ull << 31;
  const std::size_t num_templates = r.GetCount("templates", kMaxItems);
  for (std::size_t t = 0; t < num_templates; ++t) {
    Template tt;
    tt.id = r.GetString("template id", 1000);
    tt.sphere_count = static_cast<int>(r.GetCount("template spheres", kMaxItems));
    tt.sphere_begin = static_cast<int>(m.template_offset.size());
    tt.volume_m3 = r.GetPositive("template volume");
    for (int i = 0; i < 3; ++i) tt.inertia_over_density[i] = r.GetPositive("template inertia");
    tt.bounding_radius = r.GetPositive("template bounding radius");
    std::vector<clump::Sphere> spheres;
    for (int k = 0; k < tt.sphere_count; ++k) {
      m.template_offset.push_back(r.GetFiniteVector("sphere offset"));
      m.template_radius.push_back(r.GetPositive("sphere radius"));
      spheres.push_back({m.template_offset.back(), m.template_radius.back()});
    }
    tt.axis_reach = AxisReach(spheres);
    tt.max_offset = MaxCentreOffset(spheres);
    m.templates.push_back(tt);
  }
  const std::size_t num_clumps = r.GetCount("clumps", kMaxItems);
  for (std::size_t c = 0; c < num_clumps; ++c) {
    ClumpInit init;
    init.template_index = r.Get<std::int32_t>();
    init.scale = r.GetPositive("clump scale");
    init.position = r.GetFiniteVector("clump position");
    init.velocity = r.GetFiniteVector("clump velocity");
    const Vector3d angular_momentum = r.GetFiniteVector("clump angular momentum");
    const double qw = r.GetFinite("clump orientation"), qx = r.GetFinite("clump orientation"),
                 qy = r.GetFinite("clump orientation"), qz = r.GetFinite("clump orientation");
    if (!(qw * qw + qx * qx + qy * qy + qz * qz > 1e-12)) {
      r.Refuse("clump orientation's norm", std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz), "1");
    }
    init.orientation = Quaterniond(qw, qx, qy, qz);
    const int index = scene.AddClump(init);
    // Exactly as written: AddClump normalises, and the momentum must not pass through omega.
    m.c_q[static_cast<std::size_t>(index)] = Quaterniond(qw, qx, qy, qz);
    m.c_ang_mom[static_cast<std::size_t>(index)] = angular_momentum;
  }
  const std::size_t num_walls = r.GetCount("walls", kMaxItems);
  for (std::size_t i = 0; i < num_walls; ++i) {
    Wall w;
    const auto kind = r.Get<std::uint8_t>();
    if (kind != static_cast<std::uint8_t>(WallKind::kPlane) &&
        kind != static_cast<std::uint8_t>(WallKind::kBox)) {
      r.Refuse("wall kind", kind, "0 (a plane) or 1 (a box)");
    }
    w.kind = static_cast<WallKind>(kind);
    w.point = r.GetFiniteVector("wall point");
    w.normal = r.GetFiniteVector("wall normal");
    w.half = r.GetFiniteVector("wall half extents");
    if (w.kind == WallKind::kPlane && !(w.normal.squaredNorm() > 1e-12)) {
      r.Refuse("plane normal's length", w.normal.norm(), "1");
    }
    if (w.kind == WallKind::kBox && !(w.half.minCoeff() > 0.0)) {
      r.Refuse("box half extent", w.half.minCoeff(), "a number > 0");
    }
    w.velocity = r.GetFiniteVector("wall velocity");
    w.law = r.GetLaw();
    w.load.force = r.GetVector();
    w.load.moment = r.GetVector();
    w.load.contacts = r.Get<std::int32_t>();
    m.walls.push_back(w);
  }
  const std::size_t num_pairs = r.GetCount("contacts", kMaxItems);
  const auto num_spheres = static_cast<std::int32_t>(m.s_radius.size());
  for (std::size_t k = 0; k < num_pairs; ++k) {
    const auto a = r.Get<std::int32_t>();
    const auto b = r.Get<std::int32_t>();
    if (a < 0 || a >= num_spheres || b >= num_spheres ||
        (b < 0 && -1 - b >= static_cast<std::int32_t>(num_walls))) {
      throw Error(
          fmt::format("{}: contact {} names sphere or wall {} / {}, which the "
                      "checkpoint does not hold; the file is damaged",
                      file.string(),
                      k,
                      a,
                      b));
    }
    m.p_a.push_back(a);
    m.p_b.push_back(b);
    m.p_shear.push_back(r.GetFiniteVector("contact shear"));
    m.p_overlap_fraction.push_back(r.GetFinite("contact overlap"));
    internal::PairResult out;
    out.force = r.GetFiniteVector("contact force");
    out.point = r.GetFiniteVector("contact point");
    m.p_out.push_back(out);
  }
  m.stats.active_contacts = r.Get<std::int32_t>();
  m.stats.max_overlap_fraction = r.Get<double>();
  m.stats.mean_unbalanced_force_N = r.Get<double>();
  m.stats.mean_contact_force_N = r.Get<double>();
  char end[4];
  in.read(end, 4);
  if (!in || std::memcmp(end, "END", 4) != 0) {
    throw Error(fmt::format("{}: truncated: the checkpoint ends early", file.string()));
  }
  m.time = time;
  m.steps = steps;
  m.energy = e;
  m.needs_rebuild = true;
  // The spheres where the writer had them: placed from the exact orientations (AddClump placed
  // them from normalised ones), so that Contacts() before the next step gives the same normals.
  m.UpdateSpherePositions();
  return scene;
}

}  // namespace pebbledem::solver
