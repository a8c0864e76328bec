// Must not compile (ctest -R layering_probe): geometry links no render, so render's headers are
// not on its include path. tests/CMakeLists.txt checks that the error is the missing header.
#include "geometry/mesh.h"
#include "render/camera.h"

namespace texture {
Camera probe_camera();
}
