#pragma once
// VTK XML output of a scene for ParaView: every sphere as a point with its radius, the velocity
// and index of its clump (glyph the points with spheres scaled by "radius_m" to see the bed).

#include <filesystem>
#include <vector>

namespace pebbledem::solver {

class Scene;
struct ContactRecord;

// Writes the scene's spheres as a VTK XML UnstructuredGrid (.vtu, ASCII), atomically.
void WriteSpheresVtu(const std::filesystem::path& file, const Scene& scene);

// The particle velocity field: one point per clump at its centroid with "velocity_m_s" and
// "speed_m_s" (PolyData .vtp; glyph with arrows).
void WriteClumpVelocityVtp(const std::filesystem::path& file, const Scene& scene);

// Force chains: one line per pair of clumps in contact, centroid to centroid, with the summed
// contact force between them as "force_N" (magnitude) and "normal_force_N" (PolyData .vtp;
// colour or tube by force_N). Contacts with walls become lines to the contact point.
void WriteForceChainsVtp(const std::filesystem::path& file,
                         const Scene& scene,
                         const std::vector<ContactRecord>& contacts);

}  // namespace pebbledem::solver
