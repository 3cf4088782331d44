// The scene's state: options, templates, clumps, the step's driver, accessors, the state CSV
// (the other parts: scene_impl.h).

#include "pebbledem/solver/scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <ostream>

#include <fmt/format.h>
#include <omp.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/check.h"
#include "pebbledem/solver/contact_law.h"
#include "rigid_rotation.h"
#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using internal::EraseMarked;
using internal::LawOf;
using internal::MaxCentreOffset;
using internal::Template;
using internal::Wall;

void ContactProperties::Validate(std::string_view where) const {
  auto bad = [&](std::string_view field, double value, std::string_view expected) {
    throw Error::BadValue(where, field, fmt::format("{}", value), expected);
  };
  if (!(kn_N_per_m > 0.0) || !std::isfinite(kn_N_per_m))
    bad("kn_N_per_m", kn_N_per_m, "a number > 0");
  if (!(ks_N_per_m > 0.0) || !std::isfinite(ks_N_per_m))
    bad("ks_N_per_m", ks_N_per_m, "a number > 0");
  if (!(friction >= 0.0) || !std::isfinite(friction)) bad("friction", friction, "a number >= 0");
  if (!(normal_damping_ratio >= 0.0 && normal_damping_ratio < 1.0)) {
    bad("normal_damping_ratio", normal_damping_ratio, "a number in [0, 1)");
  }
  if (!(shear_damping_ratio >= 0.0 && shear_damping_ratio < 1.0)) {
    bad("shear_damping_ratio", shear_damping_ratio, "a number in [0, 1)");
  }
}

void SceneOptions::Validate() const {
  const std::string_view where = "solver options";
  auto bad = [&](std::string_view field, double value, std::string_view expected) {
    throw Error::BadValue(where, field, fmt::format("{}", value), expected);
  };
  if (!gravity_m_s2.allFinite()) bad("gravity_m_s2", gravity_m_s2.norm(), "finite components");
  if (!(density_kg_m3 > 0.0)) bad("density_kg_m3", density_kg_m3, "a number > 0");
  contact.Validate("solver options: contact");
  if (!(local_damping >= 0.0 && local_damping < 1.0)) {
    bad("local_damping", local_damping, "a number in [0, 1)");
  }
  if (!(time_step_s >= 0.0)) bad("time_step_s", time_step_s, "0 (automatic) or a number > 0");
  if (!(time_step_fraction > 0.0 && time_step_fraction <= 1.0)) {
    bad("time_step_fraction", time_step_fraction, "a number in (0, 1]");
  }
  if (!(skin_fraction > 0.0 && skin_fraction <= 2.0)) {
    bad("skin_fraction", skin_fraction, "a number in (0, 2]");
  }
  if (!(max_speed_m_s > 0.0)) bad("max_speed_m_s", max_speed_m_s, "a number > 0");
  if (!(max_overlap_fraction > 0.0 && max_overlap_fraction <= 1.0)) {
    bad("max_overlap_fraction", max_overlap_fraction, "a number in (0, 1]");
  }
  if (safety_snapshot_interval < 1) {
    bad("safety_snapshot_interval", safety_snapshot_interval, "an integer >= 1");
  }
}

Scene::Scene(const SceneOptions& options) : impl_(std::make_unique<Impl>()) {
  options.Validate();
  impl_->options = options;
  impl_->law = LawOf(options.contact);
}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

const SceneOptions& Scene::options() const {
  return impl_->options;
}

int Scene::AddTemplate(const clump::ClumpTemplate& t) {
  const std::string where = fmt::format("clump template '{}'", t.id);
  if (t.spheres.empty())
    throw Error::BadField(where, "spheres", "empty: expected at least one sphere");
  if (!(t.volume_m3 > 0.0)) {
    throw Error::BadValue(where, "volume_m3", fmt::format("{}", t.volume_m3), "a number > 0");
  }
  if (!(t.inertia_over_density_m5.minCoeff() > 0.0)) {
    throw Error::BadField(where, "inertia_over_density_m5", "expected three numbers > 0");
  }
  Template tt;
  tt.sphere_begin = static_cast<int>(impl_->template_offset.size());
  tt.sphere_count = static_cast<int>(t.spheres.size());
  tt.volume_m3 = t.volume_m3;
  tt.inertia_over_density = t.inertia_over_density_m5;
  tt.id = t.id;
  tt.bounding_radius = t.BoundingRadius();
  tt.axis_reach = AxisReach(t.spheres);
  tt.max_offset = MaxCentreOffset(t.spheres);
  for (const clump::Sphere& s : t.spheres) {
    if (!(s.radius > 0.0)) throw Error::BadField(where, "spheres", "expected radii > 0");
    impl_->template_offset.push_back(s.center);
    impl_->template_radius.push_back(s.radius);
  }
  impl_->templates.push_back(tt);
  return static_cast<int>(impl_->templates.size()) - 1;
}

int Scene::AddClump(const ClumpInit& init) {
  Impl& m = *impl_;
  if (init.template_index < 0 || init.template_index >= static_cast<int>(m.templates.size())) {
    throw Error(fmt::format("AddClump: template_index = {}: expected an index in [0, {})",
                            init.template_index,
                            m.templates.size()));
  }
  if (!(init.scale > 0.0)) {
    throw Error(fmt::format("AddClump: scale = {}: expected a number > 0", init.scale));
  }
  const Template& t = m.templates[static_cast<std::size_t>(init.template_index)];
  const double s = init.scale;
  const double mass = m.options.density_kg_m3 * t.volume_m3 * s * s * s;
  const Vector3d inertia = m.options.density_kg_m3 * t.inertia_over_density * std::pow(s, 5);
  const int c = static_cast<int>(m.c_pos.size());
  m.c_template.push_back(init.template_index);
  m.c_scale.push_back(s);
  m.c_mass.push_back(mass);
  m.c_inv_mass.push_back(1.0 / mass);
  m.c_inertia.push_back(inertia);
  m.c_isotropic.push_back(std::abs(inertia[0] - inertia[1]) <= 1e-12 * inertia[0] &&
                          std::abs(inertia[0] - inertia[2]) <= 1e-12 * inertia[0]);
  m.c_inv_inertia0.push_back(1.0 / inertia[0]);
  m.c_point.push_back(t.sphere_count == 1 && m.template_offset[t.sphere_begin].isZero());
  m.c_pos.push_back(init.position);
  m.c_vel.push_back(init.velocity);
  const Quaterniond q = init.orientation.normalized();
  m.c_q.push_back(q);
  m.c_ang_mom.push_back(internal::AngularMomentum(q, init.angular_velocity, inertia));
  m.c_omega.push_back(init.angular_velocity);
  m.c_sphere_begin.push_back(static_cast<int>(m.s_radius.size()));
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  for (int k = 0; k < t.sphere_count; ++k) {
    m.s_pos.push_back(init.position + rot * (s * m.template_offset[t.sphere_begin + k]));
    m.s_radius.push_back(s * m.template_radius[t.sphere_begin + k]);
    m.s_clump.push_back(c);
  }
  m.needs_rebuild = true;
  m.positions_current = false;
  return c;
}

void Scene::RemoveClumps(const std::vector<int>& clump_indices) {
  Impl& m = *impl_;
  const int nc = static_cast<int>(m.c_pos.size());
  std::vector<char> clump_gone(static_cast<std::size_t>(nc), 0);
  for (int c : clump_indices) {
    PEBBLEDEM_CHECK(c >= 0 && c < nc, "RemoveClumps: index out of range");
    clump_gone[static_cast<std::size_t>(c)] = 1;
  }
  // The spheres go with their clumps; survivors are renumbered in order (-1: removed).
  std::vector<char> sphere_gone(m.s_radius.size(), 0);
  std::vector<int> sphere_map(m.s_radius.size(), -1);
  int next_sphere = 0;
  for (std::size_t i = 0; i < m.s_radius.size(); ++i) {
    sphere_gone[i] = clump_gone[static_cast<std::size_t>(m.s_clump[i])];
    if (!sphere_gone[i]) sphere_map[i] = next_sphere++;
  }
  EraseMarked(m.c_template, clump_gone);
  EraseMarked(m.c_scale, clump_gone);
  EraseMarked(m.c_mass, clump_gone);
  EraseMarked(m.c_inv_mass, clump_gone);
  EraseMarked(m.c_inertia, clump_gone);
  EraseMarked(m.c_isotropic, clump_gone);
  EraseMarked(m.c_inv_inertia0, clump_gone);
  EraseMarked(m.c_point, clump_gone);
  EraseMarked(m.c_pos, clump_gone);
  EraseMarked(m.c_vel, clump_gone);
  EraseMarked(m.c_ang_mom, clump_gone);
  EraseMarked(m.c_q, clump_gone);
  EraseMarked(m.c_omega, clump_gone);
  // What the next build's skins are chosen from, for the clumps it saw (ChooseSkins).
  if (m.c_pos_at_build.size() == clump_gone.size() && m.c_half_skin.size() == clump_gone.size()) {
    EraseMarked(m.c_pos_at_build, clump_gone);
    EraseMarked(m.c_q_at_build, clump_gone);
    EraseMarked(m.c_half_skin, clump_gone);
  }
  EraseMarked(m.s_pos, sphere_gone);
  EraseMarked(m.s_radius, sphere_gone);
  m.c_sphere_begin.clear();
  m.s_clump.clear();
  for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
    m.c_sphere_begin.push_back(static_cast<int>(m.s_clump.size()));
    const int count = m.templates[static_cast<std::size_t>(m.c_template[c])].sphere_count;
    m.s_clump.insert(m.s_clump.end(), static_cast<std::size_t>(count), static_cast<int>(c));
  }

  // Keep the contact history of the survivors (the renumbering keeps the list's order).
  std::vector<char> pair_gone(m.p_a.size(), 0);
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    const int a = m.p_a[k], b = m.p_b[k];
    pair_gone[k] = sphere_gone[static_cast<std::size_t>(a)] ||
                   (b >= 0 && sphere_gone[static_cast<std::size_t>(b)]);
    m.p_a[k] = sphere_map[static_cast<std::size_t>(a)];
    if (b >= 0) m.p_b[k] = sphere_map[static_cast<std::size_t>(b)];
  }
  EraseMarked(m.p_a, pair_gone);
  EraseMarked(m.p_b, pair_gone);
  EraseMarked(m.p_shear, pair_gone);
  EraseMarked(m.p_overlap_fraction, pair_gone);
  m.needs_rebuild = true;
  m.positions_current = false;
  m.snapshot.steps = -1;
}

void Scene::Step(int n) {
  Impl& m = *impl_;
  if (m.c_pos.empty()) return;
  if (m.dt <= 0.0) {
    if (m.options.time_step_s > 0.0) {
      SetTimeStep(m.options.time_step_s);
    } else {
      m.dt = m.options.time_step_fraction * CriticalTimeStep();
    }
  }
  try {
    StepUnchecked(n);
  } catch (const InstabilityError& e) {
    if (m.options.failure_state_path.empty()) throw;
    WriteState(m.options.failure_state_path);
    throw InstabilityError(
        std::string(e.what()) + ", written to " + m.options.failure_state_path.string(),
        e.good_step());
  }
}

void Scene::StepUnchecked(int n) {
  Impl& m = *impl_;
  for (int i = 0; i < n; ++i) {
    if (m.snapshot.steps < 0 || m.steps - m.snapshot.steps >= m.options.safety_snapshot_interval) {
      m.TakeSnapshot();
    }
    const double t0 = omp_get_wtime();
    if (!m.positions_current) m.UpdateSpherePositions();
    if (m.RebuildDue()) m.RebuildNeighbors();
    const double t1 = omp_get_wtime();
    m.ComputeContacts();
    const double t2 = omp_get_wtime();
    m.AccumulateWallLoads();
    const double t3 = omp_get_wtime();
    m.Integrate();
    const double t4 = omp_get_wtime();
    m.time += m.dt;
    ++m.steps;
    ++m.stats.steps;
    m.CheckSafety();
    const double t5 = omp_get_wtime();
    m.stats.seconds_neighbors += t1 - t0;
    m.stats.seconds_contacts += t2 - t1;
    m.stats.seconds_integrate += t4 - t3;
    m.stats.seconds_other += (t3 - t2) + (t5 - t4);
  }
}

double Scene::time_s() const {
  return impl_->time;
}
std::int64_t Scene::step_count() const {
  return impl_->steps;
}
int Scene::num_clumps() const {
  return static_cast<int>(impl_->c_pos.size());
}
int Scene::num_spheres() const {
  return static_cast<int>(impl_->s_radius.size());
}
int Scene::num_templates() const {
  return static_cast<int>(impl_->templates.size());
}
int Scene::num_walls() const {
  return static_cast<int>(impl_->walls.size());
}

ClumpState Scene::clump(int index) const {
  const Impl& m = *impl_;
  PEBBLEDEM_CHECK(index >= 0 && index < num_clumps(), "clump: index out of range");
  ClumpState s;
  s.template_index = m.c_template[index];
  s.scale = m.c_scale[index];
  s.mass_kg = m.c_mass[index];
  s.principal_inertia_kg_m2 = m.c_inertia[index];
  s.position = m.c_pos[index];
  s.orientation = m.c_q[index];
  s.velocity = m.c_vel[index];
  s.angular_momentum = m.c_ang_mom[index];
  s.angular_velocity =
      internal::AngularVelocity(m.c_q[index], m.c_ang_mom[index], m.c_inertia[index]);
  return s;
}

int Scene::clump_sphere_count(int index) const {
  PEBBLEDEM_CHECK(index >= 0 && index < num_clumps(), "clump_sphere_count: index out of range");
  return impl_->templates[static_cast<std::size_t>(impl_->c_template[index])].sphere_count;
}

std::vector<Eigen::Vector4d> Scene::SpherePositions() const {
  const Impl& m = *impl_;
  std::vector<Eigen::Vector4d> out;
  out.reserve(m.s_radius.size());
  for (std::size_t c = 0; c < m.c_pos.size(); ++c) {
    const Template& t = m.templates[static_cast<std::size_t>(m.c_template[c])];
    const Eigen::Matrix3d rot = m.c_q[c].toRotationMatrix();
    for (int k = 0; k < t.sphere_count; ++k) {
      const Vector3d p = m.c_pos[c] + rot * (m.c_scale[c] * m.template_offset[t.sphere_begin + k]);
      out.emplace_back(p.x(), p.y(), p.z(), m.c_scale[c] * m.template_radius[t.sphere_begin + k]);
    }
  }
  return out;
}

EnergyReport Scene::Energy() const {
  return impl_->energy;
}

StepStatistics Scene::statistics() const {
  return impl_->stats;
}

void Scene::WriteState(const std::filesystem::path& csv) const {
  WriteFileAtomically(csv, [this](std::ostream& out) {
    out << "clump,template,scale,x_m,y_m,z_m,qw,qx,qy,qz,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,"
           "wz_rad_s,template_id\n";
    for (int c = 0; c < num_clumps(); ++c) {
      const ClumpState st = clump(c);
      out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                         c,
                         st.template_index,
                         st.scale,
                         st.position.x(),
                         st.position.y(),
                         st.position.z(),
                         st.orientation.w(),
                         st.orientation.x(),
                         st.orientation.y(),
                         st.orientation.z(),
                         st.velocity.x(),
                         st.velocity.y(),
                         st.velocity.z(),
                         st.angular_velocity.x(),
                         st.angular_velocity.y(),
                         st.angular_velocity.z(),
                         impl_->templates[static_cast<std::size_t>(st.template_index)].id);
    }
  });
}

void Scene::ScaleStiffness(double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    throw Error(fmt::format("ScaleStiffness: factor = {}: expected a number > 0", factor));
  }
  Impl& m = *impl_;
  m.law.kn *= factor;
  m.law.ks *= factor;
  m.options.contact.kn_N_per_m = m.law.kn;
  m.options.contact.ks_N_per_m = m.law.ks;
  for (Wall& w : m.walls) {
    w.law.kn *= factor;
    w.law.ks *= factor;
  }
}

void Scene::SetFriction(double between_clumps, double walls) {
  if (!(between_clumps >= 0.0) || !(walls >= 0.0) || !std::isfinite(between_clumps) ||
      !std::isfinite(walls)) {
    throw Error(
        fmt::format("SetFriction: {} and {}: expected numbers >= 0", between_clumps, walls));
  }
  Impl& m = *impl_;
  m.law.friction = between_clumps;
  m.options.contact.friction = between_clumps;
  for (Wall& w : m.walls) w.law.friction = walls;
}

std::size_t Scene::MemoryBytes() const {
  const Impl& m = *impl_;
  auto bytes = [](const auto& v) {
    return v.capacity() * sizeof(typename std::decay_t<decltype(v)>::value_type);
  };
  std::size_t total = bytes(m.template_offset) + bytes(m.template_radius) + bytes(m.templates);
  total += bytes(m.c_template) + bytes(m.c_scale) + bytes(m.c_mass) + bytes(m.c_inv_mass) +
           bytes(m.c_inertia) + bytes(m.c_pos) + bytes(m.c_vel) + bytes(m.c_ang_mom) +
           bytes(m.c_q) + bytes(m.c_omega) + bytes(m.c_sphere_begin) + bytes(m.c_isotropic) +
           bytes(m.c_inv_inertia0) + bytes(m.c_point);
  total += bytes(m.s_pos) + bytes(m.p_out) + bytes(m.c_force) + bytes(m.c_torque) +
           bytes(m.c_force_norm_sum) + bytes(m.c_pos_at_build) + bytes(m.c_q_at_build) +
           bytes(m.c_half_skin) + bytes(m.clump_listed_begin) + bytes(m.listed_spheres) +
           bytes(m.s_radius) + bytes(m.s_clump);
  total += bytes(m.p_a) + bytes(m.p_b) + bytes(m.p_shear) + bytes(m.p_overlap_fraction) +
           bytes(m.wall_pairs) + bytes(m.c_gathers) + bytes(m.gather_begin) + bytes(m.gather_pairs);
  total += bytes(m.snapshot.pos) + bytes(m.snapshot.vel) + bytes(m.snapshot.ang_mom) +
           bytes(m.snapshot.q);
  total += m.grid.MemoryBytes();
  return total;
}

}  // namespace pebbledem::solver
