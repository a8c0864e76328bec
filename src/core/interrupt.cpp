#include "core/interrupt.h"

#include <atomic>
#include <csignal>
#include <unistd.h>

namespace texture {
namespace {
std::atomic<bool> g_interrupted{false};

extern "C" void on_sigint(int) {
  if (g_interrupted.exchange(true)) _exit(130);
  const char msg[] = "\ninterrupt: finishing the current step (Ctrl-C again to quit now)\n";
  (void)!write(2, msg, sizeof(msg) - 1);
}
}  // namespace

void install_interrupt_handler() { std::signal(SIGINT, on_sigint); }
bool interrupt_requested() { return g_interrupted.load(); }
void request_interrupt() { g_interrupted = true; }
void clear_interrupt() { g_interrupted = false; }

}  // namespace texture
