#include "pebbledem/solver/vtk.h"

#include <ostream>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/solver/scene.h"

namespace pebbledem::solver {

void WriteSpheresVtu(const std::filesystem::path& file, const Scene& scene) {
  const std::vector<Eigen::Vector4d> spheres = scene.SpherePositions();
  // Owner and velocity of each sphere: spheres come in clump order.
  std::vector<int> owner;
  std::vector<Eigen::Vector3d> velocity;
  owner.reserve(spheres.size());
  velocity.reserve(spheres.size());
  for (int c = 0; c < scene.num_clumps(); ++c) {
    const Eigen::Vector3d v = scene.clump(c).velocity;
    for (int k = 0; k < scene.clump_sphere_count(c); ++k) {
      owner.push_back(c);
      velocity.push_back(v);
    }
  }
  const std::size_t n = spheres.size();
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "<UnstructuredGrid>\n";
    out << fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", n, n);
    out << "<PointData Scalars=\"radius_m\" Vectors=\"velocity_m_s\">\n"
           "<DataArray type=\"Float64\" Name=\"radius_m\" format=\"ascii\">\n";
    for (const auto& s : spheres) out << fmt::format("{}\n", s.w());
    out << "</DataArray>\n"
           "<DataArray type=\"Float64\" Name=\"velocity_m_s\" NumberOfComponents=\"3\" "
           "format=\"ascii\">\n";
    for (const auto& v : velocity) out << fmt::format("{} {} {}\n", v.x(), v.y(), v.z());
    out << "</DataArray>\n"
           "<DataArray type=\"Int32\" Name=\"clump\" format=\"ascii\">\n";
    for (int c : owner) out << c << "\n";
    out << "</DataArray>\n</PointData>\n"
           "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& s : spheres) out << fmt::format("{} {} {}\n", s.x(), s.y(), s.z());
    out << "</DataArray>\n</Points>\n<Cells>\n"
           "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << i << "\n";
    out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << i + 1 << "\n";
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << "1\n";  // VTK_VERTEX
    out << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  });
}

}  // namespace pebbledem::solver
