#pragma once
// Mesh files through assimp (src/mesh_io.cc, the one translation unit that includes it):
// binary STL, OBJ, binary PLY and glTF 2.0 binary (.glb) out; anything assimp reads in.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "pebbledem/core/enum_names.h"
#include "pebbledem/geometry/mesh.h"

namespace pebbledem::geometry {

enum class MeshFormat { kStl, kObj, kPly, kGlb };
inline constexpr EnumNames<MeshFormat, 4> kMeshFormatNames{"mesh format",
                                                           {{{MeshFormat::kStl, "stl"},
                                                             {MeshFormat::kObj, "obj"},
                                                             {MeshFormat::kPly, "ply"},
                                                             {MeshFormat::kGlb, "glb"}}}};
std::string_view ToString(MeshFormat format);            // "stl", "obj", "ply", "glb"
MeshFormat MeshFormatFromString(std::string_view name);  // throws pebbledem::Error
std::string_view Extension(MeshFormat format);           // ".stl", ...

// One scene: named shapes, each drawn at any number of placements (a clump library on a grid,
// a bed of clumps as the solver placed them). glTF keeps one mesh per shape and one node per
// placement (instancing); STL, OBJ and PLY get the placed triangles written out.
struct SceneShape {
  std::string name;
  TriangleMesh mesh;
  std::vector<Eigen::Affine3d> placements = {Eigen::Affine3d::Identity()};
};

// Lays the shapes out side by side in rows on the XY plane, `gap` apart (each keeps its own
// orientation; its one placement becomes a translation), about as many rows as columns, so a
// whole library can be looked at in one scene.
void LayOutOnGrid(std::vector<SceneShape>& shapes, double gap);

// Writes the scene atomically (a temporary file, then a rename), its coordinates in
// `length_unit` ("m" or "mm"), which the file states where its format has room for it: a binary
// STL's 80-byte header, an OBJ comment and a PLY comment each say "pebbledem length unit: mm";
// glTF's lengths are metres by its specification (glTF 2.0, 3.5.1), so a .glb takes only "m".
// Throws pebbledem::Error naming the file when assimp cannot write it.
void WriteScene(const std::filesystem::path& file,
                MeshFormat format,
                const std::vector<SceneShape>& shapes,
                std::string_view length_unit);

// The length unit a mesh file states: "m" or "mm" where WriteScene wrote it (or another program
// wrote the same words), "m" for glTF (.glb, .gltf); empty where the file says nothing.
std::string StatedLengthUnit(const std::filesystem::path& file);

// A pebble's scan rarely holds a million triangles; files that declare more than this are
// refused before they are read (a PLY header may declare 1e9 vertices in a few bytes).
inline constexpr long kDefaultMaxMeshTriangles = 5'000'000;

// Reads every mesh of a file as one triangle mesh (node transforms applied, identical vertices
// joined, polygons triangulated). Throws pebbledem::Error naming the file when it cannot be read,
// holds no triangle, or declares (in a PLY header or a binary STL's count) more than
// `max_triangles` triangles (or three times as many vertices), or more than the file's size can
// hold (truncated); a file of another format above 100 bytes a triangle is refused too.
TriangleMesh ReadMesh(const std::filesystem::path& file,
                      long max_triangles = kDefaultMaxMeshTriangles);

}  // namespace pebbledem::geometry
