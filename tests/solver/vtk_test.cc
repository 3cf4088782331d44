#include "pebbledem/solver/vtk.h"

#include <string>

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
  WriteSpheresVtu(dir / "bed.vtu", scene);
  const std::string text = testing::ReadFile(dir / "bed.vtu");
  EXPECT_NE(text.find("<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"), std::string::npos);
  // Radii: 4 mm, then the dumbbell's 3 mm twice at scale 2; clump of each sphere; the
  // dumbbell's spheres at y = 0.2, x = -+6 mm (scaled offsets).
  EXPECT_EQ(ArrayText(text, "Name=\"radius_m\" format=\"ascii\">\n"), "0.004\n0.006\n0.006\n");
  EXPECT_EQ(ArrayText(text, "Name=\"clump\" format=\"ascii\">\n"), "0\n1\n1\n");
  EXPECT_NE(text.find("-0.006 0.2 0\n0.006 0.2 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("0 0 -1.5\n0 0 -1.5\n"), std::string::npos);
  EXPECT_NE(text.find("</VTKFile>"), std::string::npos);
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
  WriteForceChainsVtp(dir / "chains.vtp", scene, contacts);
  const std::string text = testing::ReadFile(dir / "chains.vtp");
  // Three clump centroids and the wall contact's point; three lines.
  EXPECT_NE(text.find("NumberOfPoints=\"4\" NumberOfVerts=\"0\" NumberOfLines=\"3\""),
            std::string::npos)
      << text;
  EXPECT_EQ(ArrayText(text, "Name=\"force_N\" format=\"ascii\">\n"), "3\n4\n0.5\n");
  EXPECT_EQ(ArrayText(text, "Name=\"connectivity\" format=\"ascii\">\n"), "0 1\n1 2\n2 3\n");
  WriteClumpVelocityVtp(dir / "velocity.vtp", scene);
  const std::string v = testing::ReadFile(dir / "velocity.vtp");
  EXPECT_NE(v.find("NumberOfPoints=\"3\" NumberOfVerts=\"3\""), std::string::npos) << v;
}

}  // namespace
}  // namespace pebbledem::solver
