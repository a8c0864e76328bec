#include "core/json_progress.h"

#include <algorithm>
#include <cstdio>

#include "core/stopwatch.h"

namespace texture {

JsonProgress::JsonProgress(long total, long done_at_start)
    : total_(std::max(total, 1L)), done_at_start_(done_at_start), start_(std::chrono::steady_clock::now()) {}

void JsonProgress::emit(const std::string& event, long done, const nlohmann::json& fields) {
  const double elapsed = seconds_since(start_);
  const long done_here = done - done_at_start_;
  nlohmann::json line = {{"event", event},
                         {"done", done},
                         {"total", total_},
                         {"fraction", std::min(1.0, static_cast<double>(done) / static_cast<double>(total_))},
                         {"elapsed", elapsed}};
  line["eta"] =
      done_here > 0
          ? nlohmann::json(elapsed * static_cast<double>(std::max(0L, total_ - done)) / static_cast<double>(done_here))
          : nlohmann::json(nullptr);
  for (const auto& [key, value] : fields.items()) line[key] = value;
  // One write per line: a reader never sees half an object, even with other stderr output.
  const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  std::fwrite(text.data(), 1, text.size(), stderr);
  std::fflush(stderr);
}

}  // namespace texture
