#include "pebbledem/solver/vtk.h"

#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../test_support.h"
#include "pebbledem/solver/scene.h"
#include "scene_fixtures.h"

namespace pebbledem::solver {
namespace {

// The text of the data array whose opening tag ends with `tag`, up to its closing tag.
std::string ArrayText(const std::string& file_text, const std::string& tag) {
  const std::size_t start = file_text.find(tag);
  if (start == std::string::npos) return "(no " + tag + ")";
  const std::size_t begin = start + tag.size();
  return file_text.substr(begin, file_text.find('<', begin) - begin);
}

TEST(Vtk, SpheresFileHoldsEverySphereWithItsClumpAndRadius) {
  testing::TempDir dir;
  SceneOptions o;
  Scene scene(o);
  const int ball = scene.AddTemplate(clump::MakeSingleSphere("s", 0.004));
  const int pair = scene.AddTemplate(Dumbbell(0.003));
  scene.AddClump({.template_index = ball, .position = Vector3d(0.1, 0, 0)});
  scene.AddClump({.template_index = pair,
                  .position = Vector3d(0, 0.2, 0),
                  .scale = 2.0,
                  .velocity = Vector3d(0, 0, -1.5)});
  WriteSpheresVtu(dir / "bed.vtu", scene, {.strain_percent = 1.13, .time_s = 0.25});
  const std::string text = testing::ReadFile(dir / "bed.vtu");
  EXPECT_NE(text.find("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"), std::string::npos);
  // Radii: 4 mm, then the dumbbell's 3 mm twice at scale 2; clump of each sphere; the
  // dumbbell's spheres at y = 0.2, x = -+6 mm (scaled offsets).
  EXPECT_EQ(ArrayText(text, "Name=\"radius_m\" format=\"ascii\">\n"), "0.004\n0.006\n0.006\n");
  EXPECT_EQ(ArrayText(text, "Name=\"clump\" format=\"ascii\">\n"), "0\n1\n1\n");
  EXPECT_NE(text.find("-0.006 0.2 0\n0.006 0.2 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("0 0 -1.5\n0 0 -1.5\n"), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
  // The strain and time as field data, before the piece.
  EXPECT_EQ(ArrayText(text, "Name=\"strain_percent\" NumberOfTuples=\"1\" format=\"ascii\">\n"),
            "1.13\n");
  EXPECT_EQ(ArrayText(text, "Name=\"time_s\" NumberOfTuples=\"1\" format=\"ascii\">\n"), "0.25\n");
  EXPECT_LT(text.find("<FieldData>"), text.find("<Piece"));
}

TEST(Vtk, ForceChainsSumTheSphereContactsOfEachPairOfClumps) {
  testing::TempDir dir;
  Scene scene{SceneOptions{}};
  const int ball = scene.AddTemplate(clump::MakeSingleSphere("s", 0.004));
  for (int c = 0; c < 3; ++c) {
    scene.AddClump({.template_index = ball, .position = Vector3d(0.01 * c, 0, 0)});
  }
  // Two sphere contacts between clumps 0 and 1 (as two spheres of multi-sphere clumps would
  // give), one between 2 and 1 (listed the other way round), one of clump 2 with a wall.
  auto contact = [](int a, int b, const Vector3d& f, double fn) {
    ContactRecord r;
    r.clump_a = a;
    r.clump_b = b;
    r.force_on_a = f;
    r.normal_force = fn;
    r.point = Vector3d(0.02, 0, -0.004);
    return r;
  };
  const std::vector<ContactRecord> contacts = {contact(0, 1, Vector3d(-1, 0, 0), 1.0),
                                               contact(0, 1, Vector3d(-2, 0, 0), 2.0),
                                               contact(2, 1, Vector3d(4, 0, 0), 4.0),
                                               contact(2, -1, Vector3d(0, 0, 0.5), 0.5)};
  WriteForceChainsVtp(dir / "chains.vtp", scene, contacts, {});
  const std::string text = testing::ReadFile(dir / "chains.vtp");
  // Three clump centroids and the wall contact's point; three lines.
  EXPECT_NE(text.find("NumberOfPoints=\"4\" NumberOfVerts=\"0\" NumberOfLines=\"3\""),
            std::string::npos)
      << text;
  EXPECT_EQ(ArrayText(text, "Name=\"force_N\" format=\"ascii\">\n"), "3\n4\n0.5\n");
  EXPECT_EQ(ArrayText(text, "Name=\"connectivity\" format=\"ascii\">\n"), "0 1\n1 2\n2 3\n");
  WriteClumpVelocityVtp(dir / "velocity.vtp", scene, {});
  const std::string v = testing::ReadFile(dir / "velocity.vtp");
  EXPECT_NE(v.find("NumberOfPoints=\"3\" NumberOfVerts=\"3\""), std::string::npos) << v;
}

// Numbers of a data array's text.
std::vector<double> Numbers(const std::string& text) {
  std::istringstream in(text);
  std::vector<double> out;
  for (double v; in >> v;) out.push_back(v);
  return out;
}

// The apparatus file against closed forms: the container's open box has the area of its floor
// and four walls, L W + 2 (L + W) H; the plate's closed box, by the divergence theorem over its
// faces (sum of (1/3) x . n dA), the volume 8 hx hy hz, which also checks that every face's
// normal points outwards.
TEST(Vtk, TheApparatusFileHoldsTheOpenContainerAndTheClosedPlate) {
  testing::TempDir dir;
  const Apparatus a{
      Vector3d(0.3, 0.2, 0.15), Vector3d(0.15, 0.1, 0.09), Vector3d(0.05, 0.04, 0.005)};
  WriteApparatusVtp(dir / "apparatus.vtp", a, {.strain_percent = 2.26, .time_s = 1.5});
  const std::string text = testing::ReadFile(dir / "apparatus.vtp");
  EXPECT_NE(
      text.find(
          "NumberOfPoints=\"16\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfPolys=\"11\""),
      std::string::npos)
      << text;
  const std::vector<double> xyz =
      Numbers(ArrayText(text, "NumberOfComponents=\"3\" format=\"ascii\">\n"));
  const std::vector<double> ids =
      Numbers(ArrayText(text, "Name=\"connectivity\" format=\"ascii\">\n"));
  const std::vector<double> part = Numbers(ArrayText(text, "Name=\"part\" format=\"ascii\">\n"));
  ASSERT_EQ(xyz.size(), 48u);
  ASSERT_EQ(ids.size(), 44u);
  ASSERT_EQ(part.size(), 11u);
  EXPECT_EQ(Numbers(ArrayText(text, "Name=\"offsets\" format=\"ascii\">\n")).back(), 44);
  auto point = [&](double id) {
    const auto i = static_cast<std::size_t>(id);
    return Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
  };
  double container_area = 0.0, plate_volume = 0.0;
  for (std::size_t q = 0; q < 11; ++q) {
    const Vector3d p0 = point(ids[4 * q]), p1 = point(ids[4 * q + 1]), p2 = point(ids[4 * q + 2]),
                   p3 = point(ids[4 * q + 3]);
    const Vector3d area_vector = 0.5 * (p2 - p0).cross(p3 - p1);  // planar quad: n dA
    if (part[q] == 0) {
      container_area += area_vector.norm();
      // Every container face's normal points out of the box (away from its centre).
      const Vector3d centre = 0.25 * (p0 + p1 + p2 + p3);
      EXPECT_LT(area_vector.dot(0.5 * a.container_size - centre), 0.0) << q;
    } else {
      plate_volume += (0.25 * (p0 + p1 + p2 + p3)).dot(area_vector) / 3.0;
    }
  }
  EXPECT_NEAR(container_area, 0.3 * 0.2 + 2 * (0.3 + 0.2) * 0.15, 1e-12);
  EXPECT_NEAR(plate_volume, 8 * 0.05 * 0.04 * 0.005, 1e-15);
  EXPECT_EQ(ArrayText(text, "Name=\"strain_percent\" NumberOfTuples=\"1\" format=\"ascii\">\n"),
            "2.26\n");
}

TEST(Vtk, TheCollectionListsEachFileWithItsStrainAsTime) {
  testing::TempDir dir;
  WriteVtkCollection(dir / "spheres.pvd", {{0.0, "spheres_0.00.vtu"}, {1.13, "spheres_1.13.vtu"}});
  EXPECT_EQ(testing::ReadFile(dir / "spheres.pvd"),
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
            "byte_order=\"LittleEndian\">\n<Collection>\n"
            "<DataSet timestep=\"0\" part=\"0\" file=\"spheres_0.00.vtu\"/>\n"
            "<DataSet timestep=\"1.13\" part=\"0\" file=\"spheres_1.13.vtu\"/>\n"
            "</Collection>\n</VTKFile>\n");
}

}  // namespace
}  // namespace pebbledem::solver
