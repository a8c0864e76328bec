// The probe's control (ctest -R layering_probe): geometry links image, so this compiles; with the
// probe it shows that what fails there is the layer boundary, not the way the probe is built.
#include "geometry/mesh.h"
#include "image/image.h"

namespace texture {
Image probe_image();
}
