#include "pebbledem/geometry/mass_properties.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "pebbledem/core/check.h"
#include "pebbledem/core/error.h"

namespace pebbledem::geometry {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// 8-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr std::array<double, 8> kNodes = {-0.9602898564975363,
                                          -0.7966664774136267,
                                          -0.5255324099163290,
                                          -0.1834346424956498,
                                          0.1834346424956498,
                                          0.5255324099163290,
                                          0.7966664774136267,
                                          0.9602898564975363};
constexpr std::array<double, 8> kWeights = {0.1012285362903763,
                                            0.2223810344533745,
                                            0.3137066458778873,
                                            0.3626837833783620,
                                            0.3626837833783620,
                                            0.3137066458778873,
                                            0.2223810344533745,
                                            0.1012285362903763};

struct Disc {
  double x, y, r;
};

// Area moments of a plane region: A, Sx, Sy, Sxx, Syy, Sxy (integrals of 1, x, y, x^2, y^2, xy).
using AreaMoments = std::array<double, 6>;

// The contribution of the arc t in [a, b] of circle `d`, traversed counter-clockwise, to the
// boundary integrals of Green's theorem: A = int x dy, Sx = int x^2/2 dy, Sy = -int y^2/2 dx,
// Sxx = int x^3/3 dy, Syy = -int y^3/3 dx, Sxy = int x^2 y/2 dy.
void AddArc(const Disc& d, double a, double b, AreaMoments& m) {
  // Pieces of at most pi/4: 8-point Gauss-Legendre is then exact to round-off for these
  // trigonometric polynomials of degree 4.
  const int pieces = std::max(1, static_cast<int>(std::ceil((b - a) / (kPi / 4.0))));
  const double step = (b - a) / pieces;
  for (int p = 0; p < pieces; ++p) {
    const double mid = a + (p + 0.5) * step, half = 0.5 * step;
    for (std::size_t q = 0; q < kNodes.size(); ++q) {
      const double t = mid + half * kNodes[q];
      const double w = half * kWeights[q];
      const double c = std::cos(t), s = std::sin(t);
      const double x = d.x + d.r * c, y = d.y + d.r * s;
      const double dx = -d.r * s * w, dy = d.r * c * w;
      m[0] += x * dy;
      m[1] += 0.5 * x * x * dy;
      m[2] -= 0.5 * y * y * dx;
      m[3] += x * x * x / 3.0 * dy;
      m[4] -= y * y * y / 3.0 * dx;
      m[5] += 0.5 * x * x * y * dy;
    }
  }
}

// Exact area moments of a union of discs: for each circle, the arcs no other disc covers.
AreaMoments UnionOfDiscs(const std::vector<Disc>& discs) {
  AreaMoments m{};
  std::vector<std::pair<double, double>> covered;
  for (std::size_t k = 0; k < discs.size(); ++k) {
    const Disc& dk = discs[k];
    covered.clear();
    bool hidden = false;
    for (std::size_t j = 0; j < discs.size() && !hidden; ++j) {
      if (j == k) continue;
      const Disc& dj = discs[j];
      const double ex = dj.x - dk.x, ey = dj.y - dk.y;
      const double dist = std::hypot(ex, ey);
      if (dist >= dk.r + dj.r) continue;  // apart
      if (dist + dk.r <= dj.r) {          // k inside j (equal discs: the later one is hidden)
        if (dist + dk.r < dj.r || dk.r < dj.r || j < k) hidden = true;
        continue;
      }
      if (dist + dj.r <= dk.r) continue;  // j inside k
      const double phi = std::atan2(ey, ex);
      const double cos_alpha =
          std::clamp((dk.r * dk.r + dist * dist - dj.r * dj.r) / (2.0 * dk.r * dist), -1.0, 1.0);
      const double alpha = std::acos(cos_alpha);
      // The covered interval [phi - alpha, phi + alpha], split to lie in [0, 2 pi).
      double lo = phi - alpha, hi = phi + alpha;
      if (lo < 0.0) {
        lo += 2.0 * kPi;
        hi += 2.0 * kPi;
      }
      if (hi > 2.0 * kPi) {
        covered.emplace_back(lo, 2.0 * kPi);
        covered.emplace_back(0.0, hi - 2.0 * kPi);
      } else {
        covered.emplace_back(lo, hi);
      }
    }
    if (hidden) continue;
    std::sort(covered.begin(), covered.end());
    double from = 0.0;
    for (const auto& [lo, hi] : covered) {
      if (lo > from) AddArc(dk, from, lo, m);
      from = std::max(from, hi);
    }
    if (from < 2.0 * kPi) AddArc(dk, from, 2.0 * kPi, m);
  }
  return m;
}

// Volume moments: V, Mx, My, Mz, then xx, yy, zz, xy, xz, yz.
using VolumeMoments = std::array<double, 10>;

VolumeMoments Integrate(const std::vector<Eigen::Vector4d>& spheres,
                        const std::vector<double>& breaks,
                        int panels) {
  VolumeMoments v{};
  std::vector<Disc> discs;
  for (std::size_t b = 0; b + 1 < breaks.size(); ++b) {
    const double z0 = breaks[b], z1 = breaks[b + 1];
    const double width = (z1 - z0) / panels;
    for (int p = 0; p < panels; ++p) {
      const double mid = z0 + (p + 0.5) * width, half = 0.5 * width;
      for (std::size_t q = 0; q < kNodes.size(); ++q) {
        const double z = mid + half * kNodes[q];
        const double w = half * kWeights[q];
        discs.clear();
        for (const Eigen::Vector4d& s : spheres) {
          const double dz = z - s[2];
          const double r2 = s[3] * s[3] - dz * dz;
          if (r2 > 0.0) discs.push_back({s[0], s[1], std::sqrt(r2)});
        }
        if (discs.empty()) continue;
        const AreaMoments a = UnionOfDiscs(discs);
        v[0] += w * a[0];
        v[1] += w * a[1];
        v[2] += w * a[2];
        v[3] += w * z * a[0];
        v[4] += w * a[3];
        v[5] += w * a[4];
        v[6] += w * z * z * a[0];
        v[7] += w * a[5];
        v[8] += w * z * a[1];
        v[9] += w * z * a[2];
      }
    }
  }
  return v;
}

// Whether the intersection circle of spheres i and j (centre c, normal n, radius rho) lies inside
// the other spheres at 48 points around it: such a circle is not on the union's surface and
// changes no slice. (A circle exposed between the points only costs convergence speed: the
// refinement's error estimate still holds.)
bool Buried(const std::vector<Eigen::Vector4d>& spheres,
            std::size_t i,
            std::size_t j,
            const Vector3d& c,
            const Vector3d& n,
            double rho) {
  const Vector3d u = n.unitOrthogonal(), w = n.cross(u);
  constexpr int kPoints = 48;
  for (int k = 0; k < kPoints; ++k) {
    const double t = 2.0 * kPi * k / kPoints;
    const Vector3d p = c + rho * (std::cos(t) * u + std::sin(t) * w);
    bool inside = false;
    for (std::size_t s = 0; s < spheres.size() && !inside; ++s) {
      if (s == i || s == j) continue;
      inside = (p - spheres[s].head<3>()).squaredNorm() < spheres[s][3] * spheres[s][3];
    }
    if (!inside) return false;
  }
  return true;
}

// Z values where a slice's set of arcs can change: sphere poles and the Z extent of each
// pair's intersection circle.
std::vector<double> Breakpoints(const std::vector<Eigen::Vector4d>& spheres) {
  std::vector<double> z;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const Vector3d ci = spheres[i].head<3>();
    const double ri = spheres[i][3];
    z.push_back(ci.z() - ri);
    z.push_back(ci.z() + ri);
    for (std::size_t j = i + 1; j < spheres.size(); ++j) {
      const Vector3d cj = spheres[j].head<3>();
      const double rj = spheres[j][3];
      const double d = (cj - ci).norm();
      if (d >= ri + rj || d + std::min(ri, rj) <= std::max(ri, rj)) continue;
      const Vector3d n = (cj - ci) / d;
      const double along = (d * d + ri * ri - rj * rj) / (2.0 * d);
      const double rho = std::sqrt(std::max(0.0, ri * ri - along * along));
      const double centre_z = ci.z() + along * n.z();
      const double reach = rho * std::sqrt(std::max(0.0, 1.0 - n.z() * n.z()));
      if (Buried(spheres, i, j, ci + along * n, n, rho)) continue;
      z.push_back(centre_z - reach);
      z.push_back(centre_z + reach);
    }
  }
  std::sort(z.begin(), z.end());
  double span = 0.0;
  for (const Eigen::Vector4d& s : spheres) span = std::max(span, 2.0 * s[3]);
  std::vector<double> out;
  for (double value : z) {
    if (out.empty() || value - out.back() > 1e-12 * span) out.push_back(value);
  }
  return out;
}

Eigen::Matrix3d InertiaAboutCentroid(const VolumeMoments& v, Vector3d& centroid) {
  centroid = Vector3d(v[1], v[2], v[3]) / v[0];
  Eigen::Matrix3d m2;
  m2 << v[4], v[7], v[8], v[7], v[5], v[9], v[8], v[9], v[6];
  m2 -= v[0] * centroid * centroid.transpose();
  return Eigen::Matrix3d::Identity() * m2.trace() - m2;
}

}  // namespace

UnionMassProperties ComputeUnionMassProperties(const std::vector<Eigen::Vector4d>& spheres,
                                               double tolerance) {
  if (spheres.empty()) throw Error("mass properties: the clump has no sphere");
  for (const Eigen::Vector4d& s : spheres) {
    if (!(s[3] > 0.0) || !s.allFinite()) {
      throw Error(
          fmt::format("mass properties: a sphere at ({}, {}, {}) has radius {}: expected "
                      "a finite radius > 0",
                      s[0],
                      s[1],
                      s[2],
                      s[3]));
    }
  }
  const std::vector<double> breaks = Breakpoints(spheres);
  UnionMassProperties out;
  int panels = 1;
  VolumeMoments v = Integrate(spheres, breaks, panels);
  Vector3d centroid;
  Eigen::Matrix3d inertia = InertiaAboutCentroid(v, centroid);
  constexpr int kMaxPanels = 64;
  while (true) {
    const VolumeMoments finer = Integrate(spheres, breaks, 2 * panels);
    Vector3d c2;
    const Eigen::Matrix3d i2 = InertiaAboutCentroid(finer, c2);
    const double error =
        std::max(std::abs(finer[0] - v[0]) / finer[0], (i2 - inertia).norm() / i2.norm());
    panels *= 2;
    v = finer;
    centroid = c2;
    inertia = i2;
    out.relative_error = error;
    if (error <= tolerance || panels >= kMaxPanels) break;
  }
  PEBBLEDEM_CHECK(v[0] > 0.0, "a union of spheres has volume");
  out.volume = v[0];
  out.centroid = centroid;
  out.inertia = inertia;
  out.panels = panels;

  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  std::array<bool, 3> used{};
  for (int a = 0; a < 3; ++a) {
    int best = -1;
    for (int e = 0; e < 3; ++e) {
      if (used[static_cast<std::size_t>(e)]) continue;
      if (best < 0 || std::abs(eig.eigenvectors()(a, e)) > std::abs(eig.eigenvectors()(a, best))) {
        best = e;
      }
    }
    used[static_cast<std::size_t>(best)] = true;
    Vector3d axis = eig.eigenvectors().col(best);
    if (axis[a] < 0) axis = -axis;
    out.principal_axes.col(a) = axis;
    out.principal_moments[a] = eig.eigenvalues()[best];
  }
  if (out.principal_axes.determinant() < 0) out.principal_axes.col(2) *= -1.0;
  return out;
}

}  // namespace pebbledem::geometry
