#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <assimp/scene.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <assimp/Importer.hpp>

#include "../test_support.h"
#include "pebbledem/core/error.h"
#include "pebbledem/geometry/mass_properties.h"
#include "pebbledem/geometry/mesh.h"
#include "pebbledem/geometry/mesh_io.h"

namespace pebbledem::geometry {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;
constexpr double kPi = std::numbers::pi;

TEST(UnionMesh, OneSphereIsAClosedSolidOfTheSphereVolumeAndArea) {
  const double r = 0.01;
  const TriangleMesh mesh = MeshUnionOfSpheres({Vector4d(0.02, 0.0, -0.01, r)}, 2);
  const MeshProperties p = MeasureMesh(mesh);
  EXPECT_TRUE(p.closed);
  EXPECT_FALSE(p.self_intersecting);
  EXPECT_TRUE(p.outward);
  const double v = 4.0 / 3.0 * kPi * r * r * r, a = 4.0 * kPi * r * r;
  // An inscribed polyhedron: a little less than the sphere.
  EXPECT_LT(p.volume, v);
  EXPECT_NEAR(p.volume, v, 0.02 * v);
  EXPECT_NEAR(p.area, a, 0.02 * a);
  EXPECT_NEAR(p.convex_hull_volume, p.volume, 1e-3 * v);  // a sphere's mesh is near convex
  EXPECT_NEAR(p.lo.x(), 0.01, 2e-4);
  EXPECT_NEAR(p.hi.x(), 0.03, 2e-4);
}

// The library page's meshes: a sphere's mesh cut to a quarter of its triangles stays a closed,
// outward solid of the sphere's volume (Lindstrom and Turk's placement keeps the volume), every
// vertex near the sphere; a mesh already small is returned as it is; an open one is refused.
TEST(UnionMesh, ADecimatedSphereKeepsItsVolumeAndShape) {
  const double r = 0.01;
  const Vector3d c(0.02, 0.0, -0.01);
  const TriangleMesh full = MeshUnionOfSpheres({Vector4d(c.x(), c.y(), c.z(), r)}, 3);
  const int target = static_cast<int>(full.triangles.size() / 4);
  ASSERT_GT(target, 500);
  const TriangleMesh small = DecimateMesh(full, target);
  EXPECT_LE(static_cast<int>(small.triangles.size()), target);
  EXPECT_GT(static_cast<int>(small.triangles.size()), target - 10);
  const MeshProperties p = MeasureMesh(small), q = MeasureMesh(full);
  EXPECT_TRUE(p.closed);
  EXPECT_TRUE(p.outward);
  const double v = 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(p.volume, v, 0.01 * v);         // the full mesh: within 0.5 %
  EXPECT_NEAR(p.volume, q.volume, 1e-3 * v);  // the volume kept
  for (const Vector3d& x : small.vertices) EXPECT_NEAR((x - c).norm(), r, 0.01 * r);
  // 768 triangles of edge about 0.19 r: a face's sagitta e^2 / 8r is 0.5 % of r, the vertices'
  // placement off the sphere as much again (measured: 1.04 %).
  EXPECT_LT(ApproximateHausdorffDistance(full, small), 0.02 * r);
  EXPECT_EQ(DecimateMesh(full, static_cast<int>(full.triangles.size())).triangles.size(),
            full.triangles.size());
  TriangleMesh open = full;
  open.triangles.pop_back();
  EXPECT_THROW(DecimateMesh(open, target), Error);
}

TEST(UnionMesh, RefinedMeshVolumesExtrapolateToTheExactUnionVolume) {
  // Three overlapping spheres: the mesh volume's deficit quarters with each subdivision, so the
  // Richardson extrapolation of two levels is a second, independent method for the volume.
  const std::vector<Vector4d> spheres = {
      Vector4d(0, 0, 0, 1.0), Vector4d(0.9, 0.5, 0.2, 0.7), Vector4d(-0.3, 0.8, 0.6, 0.6)};
  const double exact = ComputeUnionMassProperties(spheres).volume;
  const MeshProperties p1 = MeasureMesh(MeshUnionOfSpheres(spheres, 1));
  const MeshProperties p2 = MeasureMesh(MeshUnionOfSpheres(spheres, 2));
  EXPECT_TRUE(p2.closed);
  EXPECT_FALSE(p2.self_intersecting);
  EXPECT_LT(std::abs(p2.volume - exact), std::abs(p1.volume - exact));
  const double extrapolated = p2.volume + (p2.volume - p1.volume) / 3.0;
  EXPECT_NEAR(extrapolated, exact, 2e-3 * exact);
  // Not convex: the hull holds more.
  EXPECT_GT(p2.convex_hull_volume, 1.01 * p2.volume);
}

TEST(UnionMesh, HausdorffDistanceBetweenConcentricSpheresIsTheirRadiusDifference) {
  const TriangleMesh a = MeshUnionOfSpheres({Vector4d(0, 0, 0, 1.0)}, 2);
  const TriangleMesh b = MeshUnionOfSpheres({Vector4d(0, 0, 0, 1.2)}, 2);
  // Sampled at vertices and centroids of meshes with edges ~0.1: within the edge length.
  EXPECT_NEAR(ApproximateHausdorffDistance(a, b), 0.2, 0.02);
  EXPECT_NEAR(ApproximateHausdorffDistance(a, a), 0.0, 1e-9);
}

TEST(UnionMesh, InsideTestAgreesWithTheSphere) {
  const TriangleMesh m = MeshUnionOfSpheres({Vector4d(0, 0, 0, 1.0)}, 2);
  const auto inside = InsideMesh(m, {Vector3d(0, 0, 0), Vector3d(0.9, 0, 0), Vector3d(1.1, 0, 0)});
  EXPECT_TRUE(inside[0]);
  EXPECT_TRUE(inside[1]);
  EXPECT_FALSE(inside[2]);
}

TEST(UnionMesh, AnOpenMeshIsNotClosedAndHasNoVolume) {
  TriangleMesh m = MeshUnionOfSpheres({Vector4d(0, 0, 0, 1.0)}, 1);
  m.triangles.pop_back();
  const MeshProperties p = MeasureMesh(m);
  EXPECT_FALSE(p.closed);
  EXPECT_EQ(p.volume, 0.0);
  EXPECT_THROW(InsideMesh(m, {Vector3d::Zero()}), Error);
}

class MeshRoundTrip : public ::testing::TestWithParam<MeshFormat> {};

TEST_P(MeshRoundTrip, VertexCountVolumeAndBoundingBoxSurvive) {
  const std::vector<Vector4d> spheres = {Vector4d(0, 0, 0, 0.010),
                                         Vector4d(0.012, 0.003, 0, 0.008)};
  const TriangleMesh mesh = MeshUnionOfSpheres(spheres, 1);
  const MeshProperties before = MeasureMesh(mesh);
  const pebbledem::testing::TempDir dir;
  const auto file = dir.path() / ("clump" + std::string(Extension(GetParam())));
  WriteScene(file, GetParam(), {{"clump", mesh}}, "m");
  const TriangleMesh back = ReadMesh(file);
  EXPECT_EQ(back.vertices.size(), mesh.vertices.size());
  EXPECT_EQ(back.triangles.size(), mesh.triangles.size());
  const MeshProperties after = MeasureMesh(back);
  EXPECT_TRUE(after.closed);
  EXPECT_NEAR(after.volume, before.volume, 1e-5 * before.volume);  // float storage
  EXPECT_NEAR((after.lo - before.lo).norm(), 0.0, 1e-8);
  EXPECT_NEAR((after.hi - before.hi).norm(), 0.0, 1e-8);
}

// A glb carries per-vertex normals (a viewer shades a mesh without them flat or not at all): read
// back by assimp's own importer, each one unit long and, on a sphere, along the radius (the
// exact normal) within the angle of a refined icosahedron's facets.
TEST(MeshFiles, AGlbCarriesOutwardUnitNormals) {
  const Vector3d centre(0.02, -0.01, 0.005);
  const double r = 0.01;
  const TriangleMesh mesh =
      MeshUnionOfSpheres({Vector4d(centre.x(), centre.y(), centre.z(), r)}, 2);
  const pebbledem::testing::TempDir dir;
  const auto file = dir.path() / "ball.glb";
  WriteScene(file, MeshFormat::kGlb, {{"ball", mesh}}, "m");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(file.string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  ASSERT_EQ(scene->mNumMeshes, 1u);
  const aiMesh* m = scene->mMeshes[0];
  ASSERT_TRUE(m->HasNormals());
  double worst = 1.0;
  for (unsigned v = 0; v < m->mNumVertices; ++v) {
    const Vector3d n =
        Eigen::Vector3f(m->mNormals[v].x, m->mNormals[v].y, m->mNormals[v].z).cast<double>();
    const Vector3d p =
        Eigen::Vector3f(m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z).cast<double>();
    EXPECT_NEAR(n.norm(), 1.0, 1e-5);
    worst = std::min(worst, n.dot((p - centre).normalized()));
  }
  EXPECT_GT(worst, std::cos(5.0 * kPi / 180.0));  // within 5 degrees of the radius
  // The other formats are left as they were: STL's facets carry their own normals.
}

TEST_P(MeshRoundTrip, PlacementsAreWrittenWhereTheyWereAsked) {
  const TriangleMesh mesh = MeshUnionOfSpheres({Vector4d(0, 0, 0, 1.0)}, 0);
  SceneShape shape{"ball", mesh, {}};
  for (int k = 0; k < 3; ++k) {
    shape.placements.push_back(Eigen::Affine3d(Eigen::Translation3d(5.0 * k, 0, 0)));
  }
  const pebbledem::testing::TempDir dir;
  const auto file = dir.path() / ("bed" + std::string(Extension(GetParam())));
  WriteScene(file, GetParam(), {shape}, "m");
  const TriangleMesh back = ReadMesh(file);
  EXPECT_EQ(back.vertices.size(), 3 * mesh.vertices.size());
  const MeshProperties p = MeasureMesh(back), one = MeasureMesh(mesh);
  EXPECT_NEAR(p.lo.x(), one.lo.x(), 1e-5);
  EXPECT_NEAR(p.hi.x(), one.hi.x() + 10.0, 1e-5);
  EXPECT_TRUE(p.closed);
  EXPECT_NEAR(p.volume, 3.0 * one.volume, 1e-5 * one.volume);
}

// Each file states the unit it was written in, where its format has room (STL's header, OBJ's
// and PLY's comments), and still reads as the same mesh; glTF is metres by its specification,
// and a glTF file in millimetres is refused.
TEST_P(MeshRoundTrip, TheFileStatesItsLengthUnit) {
  const TriangleMesh mesh = MeshUnionOfSpheres({Vector4d(0, 0, 0, 10.0)}, 0);
  const pebbledem::testing::TempDir dir;
  const auto file = dir.path() / ("ball" + std::string(Extension(GetParam())));
  if (GetParam() == MeshFormat::kGlb) {
    const std::string refused = pebbledem::testing::ErrorOf([&] {
      WriteScene(file, GetParam(), {{"ball", mesh}}, "mm");
    });
    EXPECT_NE(refused.find("glTF's lengths are metres"), std::string::npos) << refused;
    EXPECT_FALSE(std::filesystem::exists(file));
    WriteScene(file, GetParam(), {{"ball", mesh}}, "m");
    EXPECT_EQ(StatedLengthUnit(file), "m");
  } else {
    for (const char* unit : {"mm", "m"}) {
      WriteScene(file, GetParam(), {{"ball", mesh}}, unit);
      EXPECT_EQ(StatedLengthUnit(file), unit);
      EXPECT_EQ(ReadMesh(file).triangles.size(), mesh.triangles.size());
    }
  }
  // A file that says nothing of its unit (another program's) states none.
  std::ofstream(dir.path() / "other.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(StatedLengthUnit(dir.path() / "other.obj"), "");
}

INSTANTIATE_TEST_SUITE_P(
    EveryFormat,
    MeshRoundTrip,
    ::testing::Values(MeshFormat::kStl, MeshFormat::kObj, MeshFormat::kPly, MeshFormat::kGlb),
    [](const auto& param_info) { return std::string(ToString(param_info.param)); });

TEST(MeshFiles, BadFilesAreRefusedNamingTheFile) {
  const pebbledem::testing::TempDir dir;
  EXPECT_THROW(ReadMesh(dir.path() / "missing.stl"), Error);
  std::ofstream(dir.path() / "junk.stl") << "not a mesh at all";
  try {
    ReadMesh(dir.path() / "junk.stl");
    FAIL() << "a junk file was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("junk.stl"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MeshFormatFromString("fbx"), Error);
  // Only the formats named are read: assimp would pick a reader by content for any other name.
  std::ofstream(dir.path() / "scan.xyz") << "ply\nformat ascii 1.0\n";
  const std::string other = pebbledem::testing::ErrorOf([&] { ReadMesh(dir.path() / "scan.xyz"); });
  EXPECT_NE(other.find("scan.xyz: has the extension \".xyz\": expected .stl, .obj, .ply"),
            std::string::npos)
      << other;
}

// A cube written as six quads (OBJ and PLY) is cut into 12 triangles by the reader's own fan
// (assimp's Triangulate step aborts on some malformed PLY faces, so it is not used): closed, of
// volume 8 (a 2 x 2 x 2 cube), the exact answer.
TEST(MeshFiles, QuadFacesAreTriangulatedIntoAClosedSolidOfTheRightVolume) {
  const pebbledem::testing::TempDir dir;
  const char* const corners =
      "-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n";
  // Each face counter-clockwise seen from outside (0-based corners).
  const int quads[6][4] = {
      {0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  std::string obj, ply_faces;
  for (const char* c = corners; *c != '\0';) {
    const char* end = std::strchr(c, '\n');
    obj += "v " + std::string(c, end) + "\n";
    c = end + 1;
  }
  for (const auto& q : quads) {
    obj += fmt::format("f {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    ply_faces += fmt::format("4 {} {} {} {}\n", q[0], q[1], q[2], q[3]);
  }
  std::ofstream(dir.path() / "cube.obj") << obj;
  std::ofstream(dir.path() / "cube.ply")
      << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
         "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n"
      << corners << ply_faces;
  for (const char* name : {"cube.obj", "cube.ply"}) {
    SCOPED_TRACE(name);
    const TriangleMesh cube = ReadMesh(dir.path() / name);
    EXPECT_EQ(cube.vertices.size(), 8u);
    EXPECT_EQ(cube.triangles.size(), 12u);
    const MeshProperties p = MeasureMesh(cube);
    EXPECT_TRUE(p.closed);
    EXPECT_NEAR(std::abs(p.volume), 8.0, 1e-9);
  }
}

// A PLY header is checked line by line before assimp reads it (a header with no end_header hung
// assimp's parser): each mistake is refused naming the file and the line.
TEST(MeshFiles, AMalformedPlyHeaderIsRefusedNamingTheLine) {
  const pebbledem::testing::TempDir dir;
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  const auto refused = [&](const std::string& header) {
    std::ofstream(dir.path() / "h.ply") << header << body;
    return pebbledem::testing::ErrorOf([&] { ReadMesh(dir.path() / "h.ply"); });
  };
  const std::string vertex =
      "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  const std::string no_end = refused("ply\nformat ascii 1.0\n" + vertex + face + "and_header\n");
  EXPECT_NE(no_end.find("h.ply: PLY header line 9 (\"and_header\"): expected format, comment"),
            std::string::npos)
      << no_end;
  // assimp takes "Ply" for a PLY too, and hung on this one (fuzz/regressions/fuzz_mesh).
  const std::string capital = refused("Ply\nformat ascii 1.0\n" + vertex + face + "end_header\n");
  EXPECT_NE(capital.find("h.ply: PLY header line 1 (\"Ply\"): expected \"ply\""), std::string::npos)
      << capital;
  const std::string twice =
      refused("ply\nformat ascii 1.0\n" + vertex + face + face + "end_header\n");
  EXPECT_NE(twice.find("line 9 (\"element face 1\"): expected each element declared once"),
            std::string::npos)
      << twice;
  const std::string list = refused("ply\nformat ascii 1.0\n" + vertex +
                                   "element face 1\nproperty list u z\nend_header\n");
  EXPECT_NE(list.find("line 8 (\"property list u z\"): expected property TYPE NAME or"),
            std::string::npos)
      << list;
}

// A file that declares more than it could hold or than the limit allows is refused before it is
// read, naming the file and the count (a PLY header declaring 1e9 vertices ended in
// std::bad_alloc): a PLY header, a binary STL whose count disagrees with its size, a real STL
// above a lowered limit; a real one within it reads.
TEST(MeshFiles, DeclaredSizesAreCheckedBeforeReading) {
  const pebbledem::testing::TempDir dir;
  const auto message = [](const std::filesystem::path& file, long max_triangles) {
    return pebbledem::testing::ErrorOf([&] { ReadMesh(file, max_triangles); });
  };
  std::ofstream(dir.path() / "huge.ply")
      << "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float "
         "y\nproperty float z\nelement face 2000000000\nproperty list uchar int "
         "vertex_indices\nend_header\n0 0 0\n";
  const std::string ply = message(dir.path() / "huge.ply", kDefaultMaxMeshTriangles);
  EXPECT_NE(ply.find("huge.ply: declares 1000000000 vertices, above the limit of 15000000"),
            std::string::npos)
      << ply;
  std::ofstream(dir.path() / "lying.ply")
      << "ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\nproperty float "
         "y\nproperty float z\nelement face 10\nproperty list uchar int "
         "vertex_indices\nend_header\n0 0 0\n";
  const std::string lying = message(dir.path() / "lying.ply", kDefaultMaxMeshTriangles);
  EXPECT_NE(lying.find("declares 1000 vertices but holds"), std::string::npos) << lying;
  // A real binary STL, then its count raised: the size no longer agrees.
  const TriangleMesh mesh = MeshUnionOfSpheres({Vector4d(0, 0, 0, 0.01)}, 1);
  const auto stl = dir.path() / "ball.stl";
  WriteScene(stl, MeshFormat::kStl, {{"ball", mesh}}, "m");
  EXPECT_EQ(ReadMesh(stl, kDefaultMaxMeshTriangles).triangles.size(), mesh.triangles.size());
  const std::string few = message(stl, 10);
  EXPECT_NE(few.find(fmt::format("ball.stl: declares {} triangles, above the limit of 10",
                                 mesh.triangles.size())),
            std::string::npos)
      << few;
  std::string bytes = pebbledem::testing::ReadFile(stl);
  bytes[83] = static_cast<char>(0x7F);  // about 2.1e9 triangles declared
  std::ofstream(dir.path() / "bad.stl", std::ios::binary) << bytes;
  const std::string bad = message(dir.path() / "bad.stl", kDefaultMaxMeshTriangles);
  EXPECT_NE(bad.find("bad.stl: declares"), std::string::npos) << bad;
  bytes[83] = 0;
  bytes[80] = static_cast<char>(static_cast<unsigned char>(bytes[80]) + 1);  // one more
  std::ofstream(dir.path() / "short.stl", std::ios::binary) << bytes;
  const std::string truncated = message(dir.path() / "short.stl", kDefaultMaxMeshTriangles);
  EXPECT_NE(truncated.find("truncated or corrupt"), std::string::npos) << truncated;
}

}  // namespace
}  // namespace pebbledem::geometry
