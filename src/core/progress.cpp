#include "core/progress.h"

#include <cstdio>
#include <unistd.h>

#include "core/stopwatch.h"

namespace texture {

std::string format_duration(double seconds) {
  if (seconds < 0) seconds = 0;
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%ldh%02ldm%02lds", s / 3600, (s / 60) % 60, s % 60);
  else if (s >= 60)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%.1fs", seconds);
  return buf;
}

Progress::Progress(std::string label, long total, bool quiet)
    : label_(std::move(label)), total_(total > 0 ? total : 1), quiet_(quiet), tty_(isatty(2) != 0),
      start_(std::chrono::steady_clock::now()), last_line_(start_ - std::chrono::hours(1)) {}

Progress::~Progress() {
  if (!finished_ && tty_ && !quiet_) std::fputc('\n', stderr);
}

double Progress::elapsed_seconds() const {
  return seconds_since(start_);
}

void Progress::update(long done, const std::string& detail) {
  if (quiet_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = elapsed_seconds();
  const double frac = static_cast<double>(done) / static_cast<double>(total_);
  const double eta = done > 0 ? elapsed * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    const int width = 28;
    const int filled = static_cast<int>(frac * width + 0.5);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %3.0f%% %s elapsed %s eta %s", label_.c_str(), bar.c_str(),
                 frac * 100.0, detail.c_str(), format_duration(elapsed).c_str(),
                 done > 0 ? format_duration(eta).c_str() : "?");
    std::fflush(stderr);
  } else if (now - last_line_ >= std::chrono::seconds(5) || done >= total_) {
    // Not a terminal: one plain line at most every 5 seconds, so logs stay readable.
    last_line_ = now;
    std::fprintf(stderr, "%s: %ld/%ld %s elapsed %s eta %s\n", label_.c_str(), done, total_, detail.c_str(),
                 format_duration(elapsed).c_str(), done > 0 ? format_duration(eta).c_str() : "?");
  }
}

void Progress::finish(const std::string& detail) {
  if (finished_ || quiet_) return;
  finished_ = true;
  if (tty_) std::fputc('\n', stderr);
  std::fprintf(stderr, "%s: done in %s %s\n", label_.c_str(), format_duration(elapsed_seconds()).c_str(),
               detail.c_str());
}

}  // namespace texture
