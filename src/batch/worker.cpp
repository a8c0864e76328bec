#include "batch/worker.h"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <new>
#include <thread>

#include "batch/batch_folder.h"
#include "batch/claims.h"
#include "batch/gallery.h"
#include "core/error.h"
#include "core/interrupt.h"

namespace fs = std::filesystem;

namespace texture::batch {
namespace {

extern "C" void on_stop_signal(int) {
  request_interrupt();
  const char msg[] = "\nbatch: stopping after the current view (its checkpoint), releasing the item\n";
  (void)!write(2, msg, sizeof(msg) - 1);
}

std::string clock_text(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(text, sizeof text, "%ldm%02lds", s / 60, s % 60);
  return text;
}

// The first line of an error (libtorch's carry a stack trace).
std::string first_line(const std::string& text) {
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

void rebuild_gallery(const fs::path& out, double stale_after) {
  try {
    write_gallery(out, batch_status(out, stale_after));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "batch: warning: %s/index.html not rebuilt: %s\n", out.string().c_str(), e.what());
  }
}

}  // namespace

void install_stop_signals() {
  install_interrupt_handler();
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGUSR1, on_stop_signal);
}

int run_worker(const fs::path& out, const BatchManifest& manifest, const ItemPainter& paint,
               const WorkerOptions& options) {
  record_batch(out, manifest);
  rebuild_gallery(out, options.stale_after);
  double my_seconds = 0;
  int my_done = 0;
  while (true) {
    bool others_at_work = false;
    bool attempted = false;
    for (const BatchItem& item : manifest.items) {
      if (interrupt_requested()) return kExitStopped;
      const ItemStatus status = item_status(out, item_to_json(item), options.stale_after);
      if (status.state == "done" || status.state == "failed") continue;
      if (status.state == "running") {
        others_at_work = true;
        continue;
      }
      const fs::path dir = item_dir(out, item.id);
      const auto attempts = read_attempts(dir);
      const int next = attempts.empty() ? 1 : attempts.back().attempt + 1;
      auto claim = Claim::try_create(dir, next, options.heartbeat_every, [] { request_interrupt(); });
      if (!claim) {  // another worker was faster
        others_at_work = true;
        continue;
      }
      attempted = true;
      const int max_failures = 1 + options.retries;
      if (status.failures >= max_failures) {  // its last worker died and no retry is left
        write_item_error(dir, status.error.empty() ? "the worker painting it died" : status.error, std::nullopt,
                         next - 1, true);
        claim->finish("failed");
        rebuild_gallery(out, options.stale_after);
        continue;
      }
      if (!options.quiet)
        std::fprintf(stderr, "batch: %s: attempt %d on %s pid %ld%s\n", item.id.c_str(), next, this_host().c_str(),
                     static_cast<long>(getpid()), next > 1 ? " (resuming)" : "");
      const double start = unix_now();
      std::string error;
      bool complete = false;
      try {
        complete = paint(item, dir);
      } catch (const std::bad_alloc&) {
        error = "out of memory";
      } catch (const std::exception& e) {
        error = first_line(e.what());
      }
      if (claim->lost()) {
        std::fprintf(stderr,
                     "batch: %s: another worker took the item over (this one missed its heartbeats); "
                     "stopping\n",
                     item.id.c_str());
        return kExitStopped;
      }
      const double seconds = unix_now() - start;
      if (!error.empty()) {
        const bool final = status.failures + 1 >= max_failures;
        write_item_error(dir, error, 1, next, final);
        claim->finish("failed");
        std::fprintf(stderr, "batch: %s: failed (attempt %d%s): %s\n", item.id.c_str(), next,
                     final ? ", no retry left" : ", will retry", error.c_str());
        rebuild_gallery(out, options.stale_after);
        continue;
      }
      if (!complete) {
        claim->finish("released");
        rebuild_gallery(out, options.stale_after);
        return kExitStopped;
      }
      write_item_done(dir, seconds, next);
      claim->finish("done");
      my_seconds += seconds;
      ++my_done;
      const BatchStatus now = batch_status(out, options.stale_after);
      const int left = now.count("pending") + now.count("running");
      const int workers = 1 + now.count("running");
      std::printf("done %s\n", item.id.c_str());
      std::fflush(stdout);
      if (!options.quiet)
        std::fprintf(stderr, "batch: %s done in %.1f s (%d/%zu done, %d failed); ETA %s\n", item.id.c_str(), seconds,
                     now.count("done"), now.items.size(), now.count("failed"),
                     clock_text(left * (my_seconds / my_done) / workers).c_str());
      write_gallery(out, now);
    }
    if (attempted) continue;
    if (!others_at_work) break;
    // The rest is being painted by other workers: wait, to take an item over if one of them dies.
    for (double waited = 0; waited < options.poll_every && !interrupt_requested(); waited += 0.2)
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    if (interrupt_requested()) return kExitStopped;
  }
  const BatchStatus final_status = batch_status(out, options.stale_after);
  write_gallery(out, final_status);
  if (!options.quiet)
    std::fprintf(stderr, "batch: %d of %zu items done, %d failed (texture batch status %s)\n",
                 final_status.count("done"), final_status.items.size(), final_status.count("failed"),
                 out.string().c_str());
  return final_status.count("failed") > 0 ? kExitSomeFailed : 0;
}

}  // namespace texture::batch
