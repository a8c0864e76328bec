// Ctrl-C handling for long jobs: the first SIGINT sets a flag that the job checks between
// steps (so checkpoints stay consistent); a second SIGINT exits at once.
#pragma once

namespace texture {

void install_interrupt_handler();
bool interrupt_requested();
// The same as the first SIGINT (async-signal-safe: batch workers call it on SIGTERM / SIGUSR1).
void request_interrupt();
void clear_interrupt();  // tests only

}  // namespace texture
