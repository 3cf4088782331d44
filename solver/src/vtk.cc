#include "pebbledem/solver/vtk.h"

#include <algorithm>
#include <array>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "pebbledem/core/atomic_file.h"
#include "pebbledem/solver/scene.h"

namespace pebbledem::solver {

namespace {

// The <FieldData> element of a dataset: one-value arrays, ParaView shows them per time step.
std::string FieldData(const VtkStamp& stamp) {
  return fmt::format(
      "<FieldData>\n"
      "<DataArray type=\"Float64\" Name=\"strain_percent\" NumberOfTuples=\"1\" "
      "format=\"ascii\">\n{}\n</DataArray>\n"
      "<DataArray type=\"Float64\" Name=\"time_s\" NumberOfTuples=\"1\" "
      "format=\"ascii\">\n{}\n</DataArray>\n"
      "</FieldData>\n",
      stamp.strain_percent,
      stamp.time_s);
}

}  // namespace

void WriteSpheresVtu(const std::filesystem::path& file, const Scene& scene, const VtkStamp& stamp) {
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
    out << FieldData(stamp);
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

namespace pebbledem::solver {

namespace {

// A PolyData file of points, optional lines or quadrilaterals between them, and per-point or
// per-cell arrays.
struct PolyData {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::pair<int, int>> lines;
  std::vector<std::array<int, 4>> quads;
  std::vector<std::pair<std::string, std::vector<double>>> scalars;  // per cell if lines
  std::vector<std::pair<std::string, std::vector<Eigen::Vector3d>>> vectors;
  VtkStamp stamp;

  void Write(const std::filesystem::path& file) const {
    WriteFileAtomically(file, [this](std::ostream& out) {
      const bool polys = !quads.empty();
      const bool cells = !lines.empty() || polys;
      out << "<?xml version=\"1.0\"?>\n"
             "<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
             "<PolyData>\n";
      out << FieldData(stamp);
      out << fmt::format(
          "<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" "
          "NumberOfPolys=\"{}\">\n",
          points.size(),
          cells ? 0 : points.size(),
          lines.size(),
          quads.size());
      out << (cells ? "<CellData>\n" : "<PointData>\n");
      for (const auto& [name, values] : scalars) {
        out << fmt::format("<DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">\n", name);
        for (double v : values) out << fmt::format("{}\n", v);
        out << "</DataArray>\n";
      }
      for (const auto& [name, values] : vectors) {
        out << fmt::format(
            "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"3\" format=\"ascii\">\n",
            name);
        for (const auto& v : values) out << fmt::format("{} {} {}\n", v.x(), v.y(), v.z());
        out << "</DataArray>\n";
      }
      out << (cells ? "</CellData>\n" : "</PointData>\n");
      out << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
      for (const auto& p : points) out << fmt::format("{} {} {}\n", p.x(), p.y(), p.z());
      out << "</DataArray>\n</Points>\n";
      const char* kind = polys ? "Polys" : cells ? "Lines" : "Verts";
      out << fmt::format(
          "<{}>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n", kind);
      if (polys) {
        for (const auto& q : quads) out << fmt::format("{} {} {} {}\n", q[0], q[1], q[2], q[3]);
      } else if (cells) {
        for (const auto& [a, b] : lines) out << a << " " << b << "\n";
      } else {
        for (std::size_t i = 0; i < points.size(); ++i) out << i << "\n";
      }
      out << "</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
      const std::size_t n = polys ? quads.size() : cells ? lines.size() : points.size();
      const std::size_t per_cell = polys ? 4 : cells ? 2 : 1;
      for (std::size_t i = 0; i < n; ++i) out << per_cell * (i + 1) << "\n";
      out << fmt::format("</DataArray>\n</{}>\n</Piece>\n</PolyData>\n</VTKFile>\n", kind);
    });
  }
};

}  // namespace

void WriteClumpVelocityVtp(const std::filesystem::path& file,
                           const Scene& scene,
                           const VtkStamp& stamp) {
  PolyData pd;
  pd.stamp = stamp;
  std::vector<Eigen::Vector3d> velocity;
  std::vector<double> speed;
  for (int c = 0; c < scene.num_clumps(); ++c) {
    const ClumpState s = scene.clump(c);
    pd.points.push_back(s.position);
    velocity.push_back(s.velocity);
    speed.push_back(s.velocity.norm());
  }
  pd.scalars.emplace_back("speed_m_s", std::move(speed));
  pd.vectors.emplace_back("velocity_m_s", std::move(velocity));
  pd.Write(file);
}

void WriteForceChainsVtp(const std::filesystem::path& file,
                         const Scene& scene,
                         const std::vector<ContactRecord>& contacts,
                         const VtkStamp& stamp) {
  PolyData pd;
  pd.stamp = stamp;
  for (int c = 0; c < scene.num_clumps(); ++c) pd.points.push_back(scene.clump(c).position);
  // Sum the sphere contacts of each clump pair (sorted so each pair is one line).
  struct Link {
    int a, b;  // b < 0: a wall contact point, stored after the clump centroids
    Eigen::Vector3d force;
    double normal;
  };
  std::vector<Link> links;
  for (const auto& r : contacts) {
    if (r.clump_b >= 0) {
      const bool swap = r.clump_b < r.clump_a;
      links.push_back({swap ? r.clump_b : r.clump_a,
                       swap ? r.clump_a : r.clump_b,
                       swap ? Eigen::Vector3d(-r.force_on_a) : r.force_on_a,
                       r.normal_force});
    } else {
      pd.points.push_back(r.point);
      links.push_back(
          {r.clump_a, -static_cast<int>(pd.points.size()), r.force_on_a, r.normal_force});
    }
  }
  std::stable_sort(links.begin(), links.end(), [](const Link& x, const Link& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  std::vector<double> force, normal, to_wall;
  for (std::size_t i = 0; i < links.size();) {
    Link sum = links[i];
    std::size_t j = i + 1;
    while (j < links.size() && links[j].a == sum.a && links[j].b == sum.b && sum.b >= 0) {
      sum.force += links[j].force;
      sum.normal += links[j].normal;
      ++j;
    }
    pd.lines.emplace_back(sum.a, sum.b >= 0 ? sum.b : -sum.b - 1);
    force.push_back(sum.force.norm());
    normal.push_back(sum.normal);
    to_wall.push_back(sum.b >= 0 ? 0.0 : 1.0);
    i = j;
  }
  pd.scalars.emplace_back("force_N", std::move(force));
  pd.scalars.emplace_back("normal_force_N", std::move(normal));
  // 1: a chain from a pebble to a wall, the floor or the plate (its contact point); 0: between
  // two pebbles, their sphere contacts summed.
  pd.scalars.emplace_back("to_wall", std::move(to_wall));
  pd.Write(file);
}

namespace {

// The six faces of the box [lo, hi] (outward normals), the top face left out when `open_top`,
// appended to `pd` with cell value `part`.
void AddBoxFaces(PolyData& pd,
                 const Eigen::Vector3d& lo,
                 const Eigen::Vector3d& hi,
                 bool open_top,
                 double part,
                 std::vector<double>& parts) {
  const int base = static_cast<int>(pd.points.size());
  for (int k = 0; k < 8; ++k) {  // corner k: bit 0 x, bit 1 y, bit 2 z
    pd.points.emplace_back(
        k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  const std::array<std::array<int, 4>, 6> faces = {{{0, 2, 3, 1},    // bottom (z lo)
                                                    {0, 1, 5, 4},    // y lo
                                                    {2, 6, 7, 3},    // y hi
                                                    {0, 4, 6, 2},    // x lo
                                                    {1, 3, 7, 5},    // x hi
                                                    {4, 5, 7, 6}}};  // top (z hi)
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (open_top && f == 5) continue;
    pd.quads.push_back(
        {base + faces[f][0], base + faces[f][1], base + faces[f][2], base + faces[f][3]});
    parts.push_back(part);
  }
}

}  // namespace

void WriteApparatusVtp(const std::filesystem::path& file,
                       const Apparatus& apparatus,
                       const VtkStamp& stamp) {
  PolyData pd;
  pd.stamp = stamp;
  std::vector<double> parts;
  AddBoxFaces(pd, Eigen::Vector3d::Zero(), apparatus.container_size, true, 0.0, parts);
  AddBoxFaces(pd,
              apparatus.plate_center - apparatus.plate_half_extents,
              apparatus.plate_center + apparatus.plate_half_extents,
              false,
              1.0,
              parts);
  pd.scalars.emplace_back("part", std::move(parts));
  pd.Write(file);
}

std::string VtkFileName(std::string_view series, std::size_t index, std::string_view extension) {
  return fmt::format("{}_{:03d}.{}", series, index, extension);
}

void WriteVtkCollection(const std::filesystem::path& pvd,
                        const std::vector<std::pair<double, std::string>>& series) {
  WriteFileAtomically(pvd, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "<Collection>\n";
    for (const auto& [strain, name] : series) {
      out << fmt::format("<DataSet timestep=\"{}\" part=\"0\" file=\"{}\"/>\n", strain, name);
    }
    out << "</Collection>\n</VTKFile>\n";
  });
}

}  // namespace pebbledem::solver
