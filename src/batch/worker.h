// One batch worker (`texture batch run`): claims items one at a time (claims.h), paints each
// with the caller's painter into its run folder, records done.json / error.json, prints a line
// per finished item with the overall ETA and rebuilds OUT/index.html. Any number of workers
// may run on one folder; each waits while others hold items, so it takes over the item of a
// worker that dies, and returns once every item is done or failed.
#pragma once

#include <filesystem>
#include <functional>

#include "batch/manifest.h"

namespace texture::batch {

// Exit status of `texture batch run` when every item ended but some failed.
inline constexpr int kExitSomeFailed = 4;
// ... when it was stopped (SIGINT / SIGTERM / SIGUSR1): its item was checkpointed and released.
inline constexpr int kExitStopped = 130;

struct WorkerOptions {
  int retries = 1;  // a failed item is tried again this many times
  double stale_after = 120;
  double heartbeat_every = 10;
  double poll_every = 3;  // while other workers hold the remaining items
  bool quiet = false;
};

// Paints `item` into `dir` (resuming from its checkpoint when it has one). Returns true when
// the item is complete, false when it stopped early (interrupted); throws on failure.
using ItemPainter = std::function<bool(const BatchItem& item, const std::filesystem::path& dir)>;

// SIGTERM and SIGUSR1 (Slurm's signal before the time limit, scancel) stop a worker as the
// first SIGINT does: after the current view's checkpoint.
void install_stop_signals();

// Returns the exit status: 0 when every item is done, kExitSomeFailed, or kExitStopped.
int run_worker(const std::filesystem::path& out, const BatchManifest& manifest, const ItemPainter& paint,
               const WorkerOptions& options);

}  // namespace texture::batch
