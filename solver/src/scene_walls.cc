// Walls: infinite planes and finite boxes, their motion, removal and the loads they receive.

#include <algorithm>

#include <fmt/format.h>

#include "pebbledem/core/check.h"
#include "scene_impl.h"

namespace pebbledem::solver {

using Eigen::Vector3d;
using internal::EraseMarked;
using internal::LawOf;
using internal::Wall;
using internal::WallKind;

// Adds a wall with its own contact law (the clumps' if none is given); returns its index.
int Scene::Impl::AddWall(Wall w, const std::optional<ContactProperties>& contact) {
  const ContactProperties props = contact.value_or(options.contact);
  props.Validate("wall contact");
  w.law = LawOf(props);
  walls.push_back(w);
  needs_rebuild = true;
  return static_cast<int>(walls.size()) - 1;
}

void Scene::Impl::AccumulateWallLoads() {
  for (Wall& w : walls) w.load = WallLoad{};
  for (int k : wall_pairs) {
    if (p_overlap_fraction[static_cast<std::size_t>(k)] <= 0.0) continue;
    Wall& w = walls[static_cast<std::size_t>(-1 - p_b[static_cast<std::size_t>(k)])];
    const Vector3d on_wall = -p_out[static_cast<std::size_t>(k)].force;
    w.load.force += on_wall;
    w.load.moment += (p_out[static_cast<std::size_t>(k)].point - w.point).cross(on_wall);
    ++w.load.contacts;
  }
}

void Scene::RemoveWall(int wall) {
  Impl& m = *impl_;
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "RemoveWall: no such wall");
  m.walls.erase(m.walls.begin() + wall);
  // Contacts with that wall go; the later walls' indices move down by one (b = -1 - index, so
  // their b rises by one), which keeps the list's (a, b) order.
  const int gone = -1 - wall;
  std::vector<char> pair_gone(m.p_a.size(), 0);
  for (std::size_t k = 0; k < m.p_a.size(); ++k) {
    int& b = m.p_b[k];
    if (b == gone) {
      pair_gone[k] = 1;
    } else if (b < gone) {
      ++b;
    }
  }
  EraseMarked(m.p_a, pair_gone);
  EraseMarked(m.p_b, pair_gone);
  EraseMarked(m.p_shear, pair_gone);
  if (m.p_out.size() == pair_gone.size()) {  // this step's forces, for Contacts() until then
    EraseMarked(m.p_out, pair_gone);
  }
  EraseMarked(m.p_overlap_fraction, pair_gone);
  m.needs_rebuild = true;
  m.snapshot.steps = -1;
}

int Scene::AddPlane(const Vector3d& point,
                    const Vector3d& normal,
                    const std::optional<ContactProperties>& contact) {
  if (!(normal.norm() > 0.0) || !normal.allFinite() || !point.allFinite()) {
    throw Error("AddPlane: normal: expected a finite non-zero vector");
  }
  Wall w;
  w.kind = WallKind::kPlane;
  w.point = point;
  w.normal = normal.normalized();
  return impl_->AddWall(w, contact);
}

int Scene::AddBox(const Vector3d& center,
                  const Vector3d& half_extents,
                  const std::optional<ContactProperties>& contact) {
  if (!(half_extents.minCoeff() > 0.0) || !center.allFinite()) {
    throw Error("AddBox: half_extents: expected three numbers > 0");
  }
  Wall w;
  w.kind = WallKind::kBox;
  w.point = center;
  w.half = half_extents;
  return impl_->AddWall(w, contact);
}

void Scene::SetWallVelocity(int wall, const Vector3d& velocity) {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "SetWallVelocity: no such wall");
  impl_->walls[static_cast<std::size_t>(wall)].velocity = velocity;
}

Vector3d Scene::wall_position(int wall) const {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "wall_position: no such wall");
  return impl_->walls[static_cast<std::size_t>(wall)].point;
}

const WallLoad& Scene::wall_load(int wall) const {
  PEBBLEDEM_CHECK(wall >= 0 && wall < num_walls(), "wall_load: no such wall");
  return impl_->walls[static_cast<std::size_t>(wall)].load;
}

}  // namespace pebbledem::solver
