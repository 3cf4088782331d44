#pragma once
// VTK XML output of a scene for ParaView: every sphere as a point with its radius, the velocity
// and index of its clump (glyph the points with spheres scaled by "radius_m" to see the bed).

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace pebbledem::solver {

class Scene;
struct ContactRecord;

// What each file of a checkpoint carries as VTK field data (ParaView's "Field Data" tab, and a
// reader's FieldData arrays): the strain in percent and the simulated time in seconds.
struct VtkStamp {
  double strain_percent = 0.0;
  double time_s = 0.0;
};

// Writes the scene's spheres as a VTK XML UnstructuredGrid (.vtu, ASCII), atomically.
void WriteSpheresVtu(const std::filesystem::path& file, const Scene& scene, const VtkStamp& stamp);

// The particle velocity field: one point per clump at its centroid with "velocity_m_s" and
// "speed_m_s" (PolyData .vtp; glyph with arrows).
void WriteClumpVelocityVtp(const std::filesystem::path& file,
                           const Scene& scene,
                           const VtkStamp& stamp);

// Force chains: one line per pair of clumps in contact, centroid to centroid, with the summed
// contact force between them as "force_N" (magnitude) and "normal_force_N" (PolyData .vtp;
// colour or tube by force_N). Contacts with walls become lines to the contact point.
void WriteForceChainsVtp(const std::filesystem::path& file,
                         const Scene& scene,
                         const std::vector<ContactRecord>& contacts,
                         const VtkStamp& stamp);

// The apparatus as the plate finds it at a checkpoint: the container [0, size] with its floor
// and four side walls (the top open), and the plate's box, as quadrilaterals (PolyData .vtp)
// with the cell array "part": 0 the container, 1 the plate.
struct Apparatus {
  Eigen::Vector3d container_size = Eigen::Vector3d::Zero();
  Eigen::Vector3d plate_center = Eigen::Vector3d::Zero();
  Eigen::Vector3d plate_half_extents = Eigen::Vector3d::Zero();
};
void WriteApparatusVtp(const std::filesystem::path& file,
                       const Apparatus& apparatus,
                       const VtkStamp& stamp);

// A series' file at checkpoint `index` (0, 1, ... in strain order): "<series>_<index, at least
// 3 digits>.<extension>" (spheres_000.vtu), the integer numbering ParaView groups as one series.
// The strain of each is in its collection and in its field data.
std::string VtkFileName(std::string_view series, std::size_t index, std::string_view extension);

// A ParaView collection (.pvd) of one series: each (strain in percent, file relative to the
// collection's folder) a DataSet whose timestep is the strain, so ParaView's time is the strain.
// Atomic: rewritten whole at each checkpoint.
void WriteVtkCollection(const std::filesystem::path& pvd,
                        const std::vector<std::pair<double, std::string>>& series);

}  // namespace pebbledem::solver
