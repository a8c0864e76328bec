// Progress reporting for long work: a redrawn bar on a terminal, plain log lines otherwise.
#pragma once

#include <chrono>
#include <string>

namespace texture {

class Progress {
 public:
  // `label` prefixes every line; `total` is the number of units of this bar.
  Progress(std::string label, long total, bool quiet = false);
  ~Progress();
  // Sets the completed count and an optional detail ("view 3/10, step 12/51").
  void update(long done, const std::string& detail = "");
  void finish(const std::string& detail = "");
  double elapsed_seconds() const;

 private:
  std::string label_;
  long total_;
  bool quiet_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_line_;
};

// "1m23s" style.
std::string format_duration(double seconds);

}  // namespace texture
