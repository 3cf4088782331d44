// A sphere dropped on a floor comes to rest where its spring carries its weight: the centre at
// r - m g / kn (closed form). Built against the installed package; exits 1 if it does not.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "pebbledem/clump/clump.h"
#include "pebbledem/solver/scene.h"

int main() {
  using pebbledem::solver::Scene;
  pebbledem::solver::SceneOptions options;
  options.contact.kn_N_per_m = 1e5;
  options.local_damping = 0.7;
  Scene scene(options);
  const double r = 0.01;
  const int ball = scene.AddTemplate(pebbledem::clump::MakeSingleSphere("ball", r));
  scene.AddClump({.template_index = ball, .position = {0, 0, 1.5 * r}});
  scene.AddPlane({0, 0, 0}, {0, 0, 1});
  scene.Step(200000);
  const double mass = options.density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double expected = r - mass * 9.81 / options.contact.kn_N_per_m;
  const double z = scene.clump(0).position.z();
  std::printf("sphere at rest: z = %.9g m, closed form %.9g m\n", z, expected);
  return std::abs(z - expected) <= 1e-3 * (r - expected) ? 0 : 1;
}
