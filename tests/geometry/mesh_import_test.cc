#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "pebbledem/core/error.h"
#include "pebbledem/geometry/clump_builder.h"
#include "pebbledem/geometry/mesh.h"
#include "pebbledem/geometry/validation.h"

namespace pebbledem::geometry {
namespace {

using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// A closed latitude-longitude triangulation of the ellipsoid with semi-axes a, b, c (mm),
// turned by `turn` and moved by `shift`: an imported scan with a known answer.
TriangleMesh Ellipsoid(double a,
                       double b,
                       double c,
                       const Eigen::Matrix3d& turn,
                       const Vector3d& shift,
                       int rings = 96,
                       int segments = 192) {
  TriangleMesh m;
  m.vertices.push_back(turn * Vector3d(0, 0, c) + shift);
  for (int i = 1; i < rings; ++i) {
    const double theta = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2.0 * kPi * j / segments;
      m.vertices.push_back(turn * Vector3d(a * std::sin(theta) * std::cos(phi),
                                           b * std::sin(theta) * std::sin(phi),
                                           c * std::cos(theta)) +
                           shift);
    }
  }
  m.vertices.push_back(turn * Vector3d(0, 0, -c) + shift);
  const int south = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  }
  for (int j = 0; j < segments; ++j) {
    m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  }
  return m;
}

TEST(MeshImport, AnEllipsoidBecomesAClumpOfItsVolumeAndDimensions) {
  const double a = 21.0, b = 15.0, c = 10.5;  // the 42 x 30 x 21 mm sample pebble
  const Eigen::Matrix3d turn =
      (Eigen::AngleAxisd(0.6, Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  const TriangleMesh scan = Ellipsoid(a, b, c, turn, Vector3d(5, -7, 30));
  ClumpBuilderOptions options;
  options.target_spheres = 80;
  ClumpBuild build = BuildClumpFromMesh(scan, "ellipsoid", "ellipsoid.stl", options);
  const double v = 4.0 / 3.0 * kPi * a * b * c;
  EXPECT_NEAR(build.clump.volume_m3 * 1e9, v, 0.03 * v);               // the 3 %
  EXPECT_NEAR(build.clump.dimensions_mm.length, 2 * a, 0.02 * 2 * a);  // and 2 %
  EXPECT_NEAR(build.clump.dimensions_mm.width, 2 * b, 0.02 * 2 * b);
  EXPECT_NEAR(build.clump.dimensions_mm.height, 2 * c, 0.02 * 2 * c);
  EXPECT_EQ(build.clump.builder, "mesh-import");
  EXPECT_EQ(build.clump.spheres.size(), 80u);
  // The tessellated ellipsoid's own volume is the truth the validation compares against.
  ASSERT_TRUE(build.summary.truth_volume_mm3.has_value());
  EXPECT_NEAR(*build.summary.truth_volume_mm3, v, 0.002 * v);
  ValidationOptions vo;
  ValidateClump(build, vo);
  const clump::Validation& val = *build.clump.validation;
  ASSERT_TRUE(val.volume_error_vs_truth.has_value());
  EXPECT_NEAR(*val.volume_error_vs_truth, 0.0, 0.03);
  ASSERT_TRUE(val.hausdorff_to_truth_mm.has_value());
  EXPECT_LT(*val.hausdorff_to_truth_mm, 0.05 * 2 * a);
  EXPECT_GT(val.silhouette_iou_front, 0.95);
  ASSERT_TRUE(val.shape.has_value());
  EXPECT_NEAR(val.shape->elongation, b / a, 0.02);
  EXPECT_NEAR(val.shape->flatness, c / b, 0.03);
  // The ellipsoid's own visual hull from three axis views: the tricylinder-like excess.
  EXPECT_NEAR(val.volume_error_vs_visual_hull, v / build.summary.hull_volume_mm3 - 1.0, 0.03);
}

TEST(MeshImport, AMeshThatIsNotClosedOrHasNoVolumeIsRefused) {
  TriangleMesh open = Ellipsoid(10, 8, 6, Eigen::Matrix3d::Identity(), Vector3d::Zero(), 12, 24);
  open.triangles.resize(open.triangles.size() - 3);
  try {
    BuildClumpFromMesh(open, "open", "scan.stl", ClumpBuilderOptions{});
    FAIL() << "an open mesh was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scan.stl"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
  // Flattened to a plane: closed, but no volume.
  TriangleMesh flat = Ellipsoid(10, 8, 6, Eigen::Matrix3d::Identity(), Vector3d::Zero(), 12, 24);
  for (Vector3d& p : flat.vertices) p.z() = 0.0;
  EXPECT_THROW(BuildClumpFromMesh(flat, "flat", "flat.stl", ClumpBuilderOptions{}), Error);
}

}  // namespace
}  // namespace pebbledem::geometry
