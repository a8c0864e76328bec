// The flags of `texture paint`, `texture edit` and `texture demo`: each sets a field of
// PaintRequest (pipeline/paint_request.h), whose rules turn them into the run's MethodConfig (a
// --config file first, flags given on the command line over it; the effective config is saved
// into the run folder).
#pragma once

#include "pipeline/paint_request.h"

namespace CLI {
class App;
}

namespace texture::cli {

using PaintCliOptions = PaintRequest;

void add_paint_options(CLI::App& cmd, PaintCliOptions& o, bool with_mesh_and_output = true);

}  // namespace texture::cli
