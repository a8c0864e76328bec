// Machine-readable progress (`--progress json`): one JSON object a line on stderr, so that a
// front end (the Blender add-on in blender/texture_cpp/, a GUI, a job runner) can show the
// progress without parsing the redrawn bar. docs/PAINTING.md "Progress for front ends".
#pragma once

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

namespace texture {

class JsonProgress {
 public:
  // `total` units of work; `done_at_start` of them were done before this process (a resumed
  // run), so the estimate divides by what this process did, not by what the run did.
  JsonProgress(long total, long done_at_start);
  // Writes {"event": EVENT, "done", "total", "fraction", "elapsed" (s), "eta" (s, null while
  // unknown), and `fields`} as one line on stderr and flushes it.
  void emit(const std::string& event, long done, const nlohmann::json& fields = nlohmann::json::object());

 private:
  long total_;
  long done_at_start_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace texture
