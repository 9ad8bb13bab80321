// Compiled instead of the generated bundle when CMake found no node_modules/three at configure time
// (src/CMakeLists.txt): the watchable page then says its 3D panel is unavailable.
#include "report/threejs_bundle.hpp"

namespace promanim::report_assets {

const ThreeBundle* three_bundle() { return nullptr; }

}  // namespace promanim::report_assets
