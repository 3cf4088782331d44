// Safety: the last good state, and the checks after each step that go back to it.

#include <fmt/format.h>

#include "scene_impl.h"

namespace pebbledem::solver {

void Scene::Impl::TakeSnapshot() {
  snapshot.pos = c_pos;
  snapshot.vel = c_vel;
  snapshot.ang_mom = c_ang_mom;
  snapshot.q = c_q;
  snapshot.wall_point.clear();
  for (const Wall& w : walls) snapshot.wall_point.push_back(w.point);
  snapshot.time = time;
  snapshot.steps = steps;
}

void Scene::Impl::Fail(const std::string& what) {
  const std::int64_t bad_step = steps;
  if (snapshot.steps >= 0) {
    c_pos = snapshot.pos;
    c_vel = snapshot.vel;
    c_ang_mom = snapshot.ang_mom;
    c_q = snapshot.q;
    for (std::size_t w = 0; w < walls.size(); ++w) walls[w].point = snapshot.wall_point[w];
    time = snapshot.time;
    steps = snapshot.steps;
    needs_rebuild = true;
    p_a.clear();
    p_b.clear();
    p_shear.clear();
    p_overlap_fraction.clear();
    UpdateSpherePositions();
  }
  throw InstabilityError(fmt::format("unstable at step {} (t = {:.6g} s): {}; the scene is back "
                                     "at step {}, the last good state",
                                     bad_step,
                                     time,
                                     what,
                                     steps),
                         steps);
}

// Checks the state after a step; throws InstabilityError naming the clump and the cause.
void Scene::Impl::CheckSafety() {
  if (stats.max_overlap_fraction > options.max_overlap_fraction) {
    for (std::size_t k = 0; k < p_a.size(); ++k) {
      if (p_overlap_fraction[k] > options.max_overlap_fraction) {
        const std::string other = p_b[k] >= 0 ? fmt::format("clump {}", s_clump[p_b[k]])
                                              : fmt::format("wall {}", -1 - p_b[k]);
        Fail(
            fmt::format("clump {} and {} overlap by {:.0f}% of the smaller radius (limit {:.0f}%); "
                        "likely cause: clumps inserted overlapping, a stiffness too low for the "
                        "load, or a time step too large",
                        s_clump[p_a[k]],
                        other,
                        100.0 * p_overlap_fraction[k],
                        100.0 * options.max_overlap_fraction));
      }
    }
  }
  if (!non_finite && max_speed_sq <= options.max_speed_m_s * options.max_speed_m_s) return;
  const int nc = static_cast<int>(c_pos.size());
  for (int c = 0; c < nc; ++c) {
    if (!c_pos[c].allFinite() || !c_vel[c].allFinite() || !c_ang_mom[c].allFinite()) {
      Fail(
          fmt::format("clump {} has a non-finite position or velocity; likely cause: a time "
                      "step too large for the stiffness",
                      c));
    }
    const double speed = c_vel[c].norm();
    if (speed > options.max_speed_m_s) {
      Fail(
          fmt::format("clump {} moves at {:.3g} m/s, above max_speed_m_s = {:.3g}; likely "
                      "cause: a time step too large for the stiffness, or clumps inserted "
                      "overlapping",
                      c,
                      speed,
                      options.max_speed_m_s));
    }
  }
}

}  // namespace pebbledem::solver
