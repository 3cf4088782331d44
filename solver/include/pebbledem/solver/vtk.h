#pragma once
// VTK XML output of a scene for ParaView: every sphere as a point with its radius, the velocity
// and index of its clump (glyph the points with spheres scaled by "radius_m" to see the bed).

#include <filesystem>

namespace pebbledem::solver {

class Scene;

// Writes the scene's spheres as a VTK XML UnstructuredGrid (.vtu, ASCII), atomically.
void WriteSpheresVtu(const std::filesystem::path& file, const Scene& scene);

}  // namespace pebbledem::solver
