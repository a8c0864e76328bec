// `texture batch run`'s options (cmd_batch.cpp parses them, cmd_batch_run.cpp paints).
#pragma once

#include <string>

#include "cli/paint_options.h"
#include "cli/run_state.h"

namespace texture::cli {

struct BatchRunOptions {
  std::string manifest;
  std::string out;
  PaintCliOptions paint;                 // paint's model and config flags, for every item
  GivenFlags given;                      // which of them were typed
  std::vector<std::string> paint_flags;  // ... as typed ("--steps", "20", ...)
  int retries = 1;
  double stale_after = 120;
  double heartbeat_every = 10;
};

// Paints the manifest's items; returns the exit status (batch/worker.h).
int run_batch(const BatchRunOptions& options);

}  // namespace texture::cli
