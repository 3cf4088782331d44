// Every use of assimp in pebbledem, in one translation unit.
#include "pebbledem/geometry/mesh_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/core/error.h"

namespace pebbledem::geometry {
namespace fs = std::filesystem;

namespace {

// assimp's exporter ids.
const char* AssimpId(MeshFormat format) {
  switch (format) {
    case MeshFormat::kStl:
      return "stlb";
    case MeshFormat::kObj:
      return "obj";
    case MeshFormat::kPly:
      return "plyb";
    case MeshFormat::kGlb:
      return "glb2";
  }
  return "";
}

// with_normals: per-vertex normals, the sum of the faces' area vectors around each vertex made
// unit (a glTF viewer shades a mesh without them flat, or not at all).
aiMesh* MakeMesh(const std::string& name, const TriangleMesh& m, bool with_normals) {
  auto* mesh = new aiMesh();
  mesh->mName = aiString(name);
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mMaterialIndex = 0;
  mesh->mNumVertices = static_cast<unsigned>(m.vertices.size());
  mesh->mVertices = new aiVector3D[m.vertices.size()];
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d& v = m.vertices[i];
    mesh->mVertices[i] = aiVector3D(
        static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()), static_cast<ai_real>(v.z()));
  }
  mesh->mNumFaces = static_cast<unsigned>(m.triangles.size());
  mesh->mFaces = new aiFace[m.triangles.size()];
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    aiFace& face = mesh->mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (std::size_t k = 0; k < 3; ++k) face.mIndices[k] = static_cast<unsigned>(m.triangles[f][k]);
  }
  if (with_normals) {
    std::vector<Eigen::Vector3d> sum(m.vertices.size(), Eigen::Vector3d::Zero());
    for (const auto& t : m.triangles) {
      const Eigen::Vector3d area =
          (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
      for (int k = 0; k < 3; ++k) sum[t[k]] += area;
    }
    mesh->mNormals = new aiVector3D[m.vertices.size()];
    for (std::size_t i = 0; i < sum.size(); ++i) {
      const Eigen::Vector3d n =
          sum[i].norm() > 0.0 ? sum[i].normalized() : Eigen::Vector3d::UnitZ();
      mesh->mNormals[i] = aiVector3D(
          static_cast<ai_real>(n.x()), static_cast<ai_real>(n.y()), static_cast<ai_real>(n.z()));
    }
  }
  return mesh;
}

aiMatrix4x4 ToAssimp(const Eigen::Affine3d& t) {
  const Eigen::Matrix4d m = t.matrix();
  aiMatrix4x4 out;
  for (unsigned r = 0; r < 4; ++r) {
    for (unsigned c = 0; c < 4; ++c) out[r][c] = static_cast<ai_real>(m(r, c));
  }
  return out;
}

// The scene assimp exports. glTF: one mesh per shape, one node per placement. Others: each
// placement's triangles baked into a mesh of their own under the root (their exporters do not
// all apply node transforms).
std::unique_ptr<aiScene> MakeScene(MeshFormat format, const std::vector<SceneShape>& shapes) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("pebbledem");
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial*[1];
  scene->mMaterials[0] = new aiMaterial();
  const aiColor4D stone(0.62f, 0.58f, 0.52f, 1.0f);
  scene->mMaterials[0]->AddProperty(&stone, 1, AI_MATKEY_COLOR_DIFFUSE);
  const aiString name("stone");
  scene->mMaterials[0]->AddProperty(&name, AI_MATKEY_NAME);

  std::vector<aiMesh*> meshes;
  std::vector<aiNode*> nodes;
  if (format == MeshFormat::kGlb) {
    for (const SceneShape& s : shapes) {
      const auto index = static_cast<unsigned>(meshes.size());
      meshes.push_back(MakeMesh(s.name, s.mesh, true));
      for (std::size_t p = 0; p < s.placements.size(); ++p) {
        auto* node =
            new aiNode(s.placements.size() == 1 ? s.name : fmt::format("{}#{}", s.name, p));
        node->mTransformation = ToAssimp(s.placements[p]);
        node->mNumMeshes = 1;
        node->mMeshes = new unsigned[1]{index};
        nodes.push_back(node);
      }
    }
  } else {
    for (const SceneShape& s : shapes) {
      for (std::size_t p = 0; p < s.placements.size(); ++p) {
        TriangleMesh placed = s.mesh;
        for (Eigen::Vector3d& v : placed.vertices) v = s.placements[p] * v;
        const auto index = static_cast<unsigned>(meshes.size());
        const std::string mesh_name =
            s.placements.size() == 1 ? s.name : fmt::format("{}_{}", s.name, p);
        meshes.push_back(MakeMesh(mesh_name, placed, false));
        auto* node = new aiNode(mesh_name);
        node->mNumMeshes = 1;
        node->mMeshes = new unsigned[1]{index};
        nodes.push_back(node);
      }
    }
  }
  scene->mNumMeshes = static_cast<unsigned>(meshes.size());
  scene->mMeshes = new aiMesh*[meshes.size()];
  std::copy(meshes.begin(), meshes.end(), scene->mMeshes);
  scene->mRootNode->mNumChildren = static_cast<unsigned>(nodes.size());
  scene->mRootNode->mChildren = new aiNode*[nodes.size()];
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    nodes[n]->mParent = scene->mRootNode;
    scene->mRootNode->mChildren[n] = nodes[n];
  }
  return scene;
}

}  // namespace

std::string_view ToString(MeshFormat format) {
  return kMeshFormatNames.Name(format);
}

MeshFormat MeshFormatFromString(std::string_view name) {
  return kMeshFormatNames.Parse(name);
}

std::string_view Extension(MeshFormat format) {
  switch (format) {
    case MeshFormat::kStl:
      return ".stl";
    case MeshFormat::kObj:
      return ".obj";
    case MeshFormat::kPly:
      return ".ply";
    case MeshFormat::kGlb:
      return ".glb";
  }
  return "";
}

void LayOutOnGrid(std::vector<SceneShape>& shapes, double gap) {
  if (shapes.empty()) return;
  const auto columns =
      static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(shapes.size()))));
  double y = 0.0;
  for (std::size_t row_start = 0; row_start < shapes.size(); row_start += columns) {
    const std::size_t row_end = std::min(shapes.size(), row_start + columns);
    double x = 0.0, depth = 0.0;
    for (std::size_t i = row_start; i < row_end; ++i) {
      const Eigen::AlignedBox3d box = BoundingBox(shapes[i].mesh);
      const Eigen::Vector3d lo = box.min(), size = box.sizes();
      shapes[i].placements = {
          Eigen::Affine3d(Eigen::Translation3d(x - lo.x(), y - lo.y(), -lo.z()))};
      x += size.x() + gap;
      depth = std::max(depth, size.y());
    }
    y += depth + gap;
  }
}

namespace {

constexpr std::string_view kUnitStamp = "pebbledem length unit: ";

}  // namespace

void WriteScene(const fs::path& file,
                MeshFormat format,
                const std::vector<SceneShape>& shapes,
                std::string_view length_unit) {
  if (shapes.empty()) throw Error::BadFile(file.string(), "nothing to write: no mesh");
  if (length_unit != "m" && length_unit != "mm") {
    throw Error::BadValue(file.string(), "length unit", std::string(length_unit), "m or mm");
  }
  if (format == MeshFormat::kGlb && length_unit != "m") {
    throw Error::BadValue(file.string(),
                          "length unit",
                          std::string(length_unit),
                          "m: glTF's lengths are metres (glTF 2.0, section 3.5.1)");
  }
  const std::unique_ptr<aiScene> scene = MakeScene(format, shapes);
  // The exporter writes to a path of its own; the rename makes the file appear whole. OBJ also
  // writes a material library beside it, named after the file.
  Assimp::Exporter exporter;
  Assimp::ExportProperties properties;
  const aiExportDataBlob* blob =
      exporter.ExportToBlob(scene.get(), AssimpId(format), 0, &properties);
  if (blob == nullptr) {
    throw Error::BadFile(
        file.string(),
        fmt::format(
            "assimp could not write it as {}: {}", ToString(format), exporter.GetErrorString()));
  }
  // The first blob is the file; OBJ's second is its material library.
  std::string main(static_cast<const char*>(blob->data), blob->size);
  if (format == MeshFormat::kObj && blob->next != nullptr) {
    const fs::path mtl = fs::path(file).replace_extension(".mtl");
    const std::string library(static_cast<const char*>(blob->next->data), blob->next->size);
    WriteTextAtomically(mtl, library);
    // assimp names the material library after its blob; point the OBJ at the file written.
    const std::string default_name = "mtllib $blobfile.mtl";
    const std::size_t at = main.find(default_name);
    if (at != std::string::npos) {
      main.replace(at, default_name.size(), "mtllib " + mtl.filename().string());
    }
  }
  // The unit, where the format has room for it.
  const std::string stamp = std::string(kUnitStamp) + std::string(length_unit);
  if (format == MeshFormat::kStl && main.size() >= 84) {
    std::string header = stamp;  // never "solid ...": that begins an ASCII STL
    header.resize(80, ' ');
    main.replace(0, 80, header);
  } else if (format == MeshFormat::kObj) {
    main.insert(0, "# " + stamp + "\n");
  } else if (format == MeshFormat::kPly) {
    // After "ply" and the format line: comments may stand anywhere in the header after them.
    const std::size_t first = main.find('\n');
    const std::size_t second = first == std::string::npos ? first : main.find('\n', first + 1);
    if (second != std::string::npos) main.insert(second + 1, "comment " + stamp + "\n");
  }
  WriteTextAtomically(file, main);
}

namespace {

std::string Lowercase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

std::string LowerExtension(const fs::path& file) {
  return Lowercase(file.extension().string());
}

// A PLY header as the format defines it (Turk's PLY: "ply", format, comment, obj_info, element
// NAME COUNT, property TYPE NAME, property list COUNT_TYPE ITEM_TYPE NAME, end_header), checked
// before assimp reads it: assimp 5.2's PLY parser hung on a header that never ends (end_header
// misspelt or cut off) and leaked on a malformed list property (both found by fuzz/fuzz_mesh).
// `head` is the file's beginning; `whole_file` when it is all of it. Returns the vertex and face
// counts; throws Error naming the file and the line.
std::pair<long, long> CheckPlyHeader(const std::string& head,
                                     bool whole_file,
                                     const fs::path& file) {
  static const std::set<std::string> kTypes = {"char",
                                               "uchar",
                                               "short",
                                               "ushort",
                                               "int",
                                               "uint",
                                               "float",
                                               "double",
                                               "int8",
                                               "uint8",
                                               "int16",
                                               "uint16",
                                               "int32",
                                               "uint32",
                                               "float32",
                                               "float64"};
  std::istringstream lines(head);
  std::string line;
  long vertices = 0, faces = 0;
  std::set<std::string> elements;
  int number = 0;
  while (std::getline(lines, line)) {
    if (lines.eof() && !whole_file) break;  // a line cut off at the end of what was read
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream in(line);
    std::vector<std::string> w{std::istream_iterator<std::string>(in),
                               std::istream_iterator<std::string>()};
    const auto bad = [&](const std::string& expected) {
      throw Error::BadFile(
          file.string(),
          fmt::format(
              "PLY header line {} (\"{}\"): expected {}", number, line.substr(0, 60), expected));
    };
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") return {vertices, faces};
    if (number == 1) {
      if (w.size() != 1 || w[0] != "ply") bad("\"ply\"");
    } else if (w[0] == "format") {
      if (w.size() != 3) bad("format ascii|binary_little_endian|binary_big_endian 1.0");
    } else if (w[0] == "element") {
      char* end = nullptr;
      const long count = w.size() == 3 ? std::strtol(w[2].c_str(), &end, 10) : -1;
      if (w.size() != 3 || *end != '\0' || count < 0) bad("element NAME COUNT");
      if (!elements.insert(w[1]).second) bad("each element declared once");
      if (w[1] == "vertex") vertices = count;
      if (w[1] == "face") faces = count;
    } else if (w[0] == "property") {
      if (elements.empty()) bad("an element before its properties");
      const bool list = w.size() == 5 && w[1] == "list" && kTypes.count(w[2]) && kTypes.count(w[3]);
      const bool scalar = w.size() == 3 && kTypes.count(w[1]);
      if (!list && !scalar) bad("property TYPE NAME or property list COUNT_TYPE ITEM_TYPE NAME");
    } else {
      bad("format, comment, element, property or end_header");
    }
  }
  throw Error::BadFile(file.string(),
                       fmt::format("the PLY header has no end_header line in its first {} bytes: "
                                   "expected a header ending with end_header",
                                   head.size()));
}

// What a mesh file declares before it is read: a PLY header's element counts, a binary STL's
// triangle count (checked against the file's size), or, for any other format, its size.
void CheckDeclaredSize(const fs::path& file, long max_triangles) {
  const auto size = static_cast<long>(fs::file_size(file));
  std::ifstream in(file, std::ios::binary);
  std::string head(static_cast<std::size_t>(std::min<long>(size, 4096)), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  const auto refuse = [&](const std::string& why) { throw Error::BadFile(file.string(), why); };
  const auto limit = [&](const char* what, long n, long most) {
    if (n > most) {
      refuse(
          fmt::format("declares {} {}, above the limit of {} (import --max-triangles {} "
                      "triangles): expected one pebble's scan, decimated if need be",
                      n,
                      what,
                      most,
                      max_triangles));
    }
  };
  // A PLY by its name or by its first word in any case: assimp's PLY reader takes both.
  if (Lowercase(head.substr(0, 3)) == "ply" || LowerExtension(file) == ".ply") {
    const auto [vertices, faces] =
        CheckPlyHeader(head, static_cast<long>(head.size()) == size, file);
    limit("vertices", vertices, 3 * max_triangles);
    limit("faces", faces, max_triangles);
    // At least "0 0 0\n" (6 bytes) a vertex in ASCII, 12 bytes in binary.
    if (6 * vertices > size) {
      refuse(fmt::format(
          "declares {} vertices but holds {} bytes: truncated or not a PLY file", vertices, size));
    }
    return;
  }
  const bool ascii_stl = head.rfind("solid", 0) == 0 && head.find("facet") != std::string::npos;
  if (!ascii_stl && (file.extension() == ".stl" || file.extension() == ".STL") && size >= 84) {
    std::uint32_t count = 0;
    for (int k = 3; k >= 0; --k) {
      count = (count << 8) | static_cast<unsigned char>(head[static_cast<std::size_t>(80 + k)]);
    }
    limit("triangles", static_cast<long>(count), max_triangles);
    if (84 + 50 * static_cast<long>(count) != size) {
      refuse(
          fmt::format("a binary STL declaring {} triangles is {} bytes, not {}: truncated or "
                      "corrupt",
                      count,
                      size,
                      84 + 50 * static_cast<long>(count)));
    }
    return;
  }
  if (size > 100 * max_triangles) {
    refuse(
        fmt::format("{} bytes is above 100 bytes a triangle for the limit of {} triangles "
                    "(import --max-triangles)",
                    size,
                    max_triangles));
  }
}

}  // namespace

TriangleMesh ReadMesh(const fs::path& file, long max_triangles) {
  if (!fs::is_regular_file(file)) {
    throw Error::BadFile(file.string(),
                         "cannot be read (expected a mesh file: STL, OBJ, PLY, glTF)");
  }
  // Only the formats named: assimp picks a reader by content where the name says nothing, and
  // one it was not asked for (a PLY reader for any file holding "ply" near its start) is one
  // more parser a stranger's file reaches.
  static const std::set<std::string> kReadable = {".stl", ".obj", ".ply", ".gltf", ".glb"};
  if (kReadable.count(LowerExtension(file)) == 0) {
    throw Error::BadFile(file.string(),
                         fmt::format("has the extension \"{}\": expected .stl, .obj, .ply, .gltf "
                                     "or .glb (a mesh file: STL, OBJ, PLY, glTF)",
                                     file.extension().string().substr(0, 20)));
  }
  CheckDeclaredSize(file, max_triangles);
  Assimp::Importer importer;
  // Keep vertices where the file put them: no normals or other processing beyond these. The
  // data structure is validated first (a face index out of range is refused, where assimp's
  // later steps abort: found by fuzz/fuzz_mesh); polygons are triangulated below, not by
  // aiProcess_Triangulate, whose ai_assert (compiled into Debian's assimp 5.2.5) aborts the
  // program on a malformed PLY face list.
  const aiScene* scene =
      importer.ReadFile(file.string(),
                        aiProcess_ValidateDataStructure | aiProcess_JoinIdenticalVertices |
                            aiProcess_PreTransformVertices);
  if (scene == nullptr) {
    throw Error::BadFile(file.string(),
                         fmt::format("not a mesh assimp can read: {}", importer.GetErrorString()));
  }
  // Vertices at the same position are one vertex (STL stores each triangle's corners apart, and
  // assimp keeps corners with different normals apart), so a closed surface reads as closed.
  TriangleMesh out;
  std::map<std::array<float, 3>, int> index_of;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    std::vector<int> index(mesh->mNumVertices);
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      const auto [it, added] = index_of.try_emplace(std::array<float, 3>{p.x, p.y, p.z},
                                                    static_cast<int>(out.vertices.size()));
      if (added) out.vertices.emplace_back(p.x, p.y, p.z);
      index[v] = it->second;
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      // Points and lines are skipped; a polygon is cut into a fan of triangles from its first
      // corner (a scan's quads are convex).
      for (unsigned k = 2; k < face.mNumIndices; ++k) {
        out.triangles.push_back(
            {index[face.mIndices[0]], index[face.mIndices[k - 1]], index[face.mIndices[k]]});
      }
    }
  }
  if (out.triangles.empty()) throw Error::BadFile(file.string(), "holds no triangle");
  return out;
}

std::string StatedLengthUnit(const fs::path& file) {
  const std::string extension = LowerExtension(file);
  if (extension == ".glb" || extension == ".gltf") return "m";
  std::ifstream in(file, std::ios::binary);
  std::string head(512, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
  const std::size_t at = head.find(kUnitStamp);
  if (at == std::string::npos) return "";
  std::size_t end = at + kUnitStamp.size();
  while (end < head.size() && std::isalpha(static_cast<unsigned char>(head[end]))) ++end;
  const std::string unit = head.substr(at + kUnitStamp.size(), end - at - kUnitStamp.size());
  return unit == "m" || unit == "mm" ? unit : "";
}

}  // namespace pebbledem::geometry
