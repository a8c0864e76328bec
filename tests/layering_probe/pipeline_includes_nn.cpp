// Must not compile: pipeline is torch-free and below nn, so nn's headers (all libtorch code
// lives under src/nn/) are not on its include path (tests/CMakeLists.txt, layering_probe_nn_fails).
#include "nn/diffusion_generator.h"

int layering_probe_nn() { return 0; }
