// The OFF header's rules in one place, for the pre-check (io/validate_off.cpp) and the one-pass
// reader (io/off_reader.cpp): the magic word (OFF with the S, T, C, N prefixes), the vertex and
// face counts, and the counts against the bytes the file has left.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "io/text_tokens.h"

namespace texture {

// An OFF file's content lines: comments ('#' to the end of the line) and blank lines skipped.
class OffLines {
 public:
  explicit OffLines(std::string_view text) : lines_(text) {}
  // The next content line's tokens; false at the end of the file.
  bool next(std::vector<std::string_view>& tokens) {
    std::string_view line;
    while (lines_.next(line)) {
      number_ = lines_.number();
      const std::size_t hash = line.find('#');
      text_tokens::split_into(hash == std::string_view::npos ? line : line.substr(0, hash), tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  }
  std::size_t number() const { return number_; }  // of the line `next` read last
  std::size_t remaining() const { return lines_.remaining(); }

 private:
  text_tokens::Lines lines_;
  std::size_t number_ = 0;
};

struct OffCounts {
  long long vertices = 0, faces = 0;
};

// Reads the header from `lines` (left before the first vertex line) and checks it; throws
// Error "PATH: problem". `file_size` is for the message.
OffCounts read_off_header(const std::string& path, OffLines& lines, std::vector<std::string_view>& tokens,
                          std::size_t file_size);

}  // namespace texture
