// texture-nn's part (docs/ARCHITECTURE.md, "Two binaries"): every command, with
// libtorch. The `texture` front end execs this binary for the commands it does
// not hold.
#include <cstdio>
#include <cstdlib>

#include "cli/registry.h"
#include "nn/adam/projection_adam.h"

namespace texture::cli {

void prepare_binary(int argc, char **argv) {
  install_adam_projection();
}

void run_in_network_binary() {
  std::fprintf(stderr, "error: internal: this command cannot run in texture-nn either\n");
  std::exit(1);
}

}  // namespace texture::cli
