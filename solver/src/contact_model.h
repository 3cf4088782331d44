#pragma once
// The contact law's slot in the engine. The contact loop (scene_contacts.cc) measures each
// touching pair into ContactKinematics, hands it with the pair's shear history to
// EvaluateContact, and takes back a ContactForce; the neighbour list carries the history across
// rebuilds and the checkpoint stores it with the law's parameters. Another law (Hertz-Mindlin)
// is another ContactLaw and EvaluateContact here, and its parameters in the checkpoint's
// Put/GetLaw: the loops stay as they are.

#include <Eigen/Core>

#include "linear_contact.h"

namespace pebbledem::solver::internal {

// The parameters of one pair of materials' law (between clumps, or a wall's).
using ContactLaw = LinearLaw;

// What the loop knows of a touching pair when it asks for its force.
struct ContactKinematics {
  Eigen::Vector3d normal;  // unit, from sphere a towards b (or the wall)
  double overlap = 0.0;    // m, > 0
  Eigen::Vector3d v_rel;   // of a's material point at the contact relative to b's, m/s
  double m_eff = 0.0;      // effective mass, kg (a wall: a's clump's mass)
  double radius_a = 0.0;   // m
  double radius_b = 0.0;   // m; 0 for a wall
};

[[gnu::always_inline]] inline ContactForce EvaluateContact(const ContactLaw& law,
                                                           const ContactKinematics& contact,
                                                           double dt,
                                                           const Eigen::Vector3d& shear_old) {
  return LinearContactForce(
      law, contact.normal, contact.overlap, contact.v_rel, contact.m_eff, dt, shear_old);
}

}  // namespace pebbledem::solver::internal
