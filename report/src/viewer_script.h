#pragma once
// The report page's 3D viewer (report/viewer/viewer.js with three.js), bundled by esbuild at
// build time and compiled in as text (report/CMakeLists.txt).

#include <string>

namespace pebbledem::report {

#ifdef PEBBLEDEM_HAS_VIEWER
std::string ViewerScript();
#endif

}  // namespace pebbledem::report
