// Errors a user can act on. Every layer throws texture::Error with a message that names the
// file (or argument) and the problem; the CLI prints it as one line and exits non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace texture {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// "PATH: problem" -- the one shape of every file-related error message.
[[noreturn]] void fail(const std::string& message);
[[noreturn]] void fail_file(const std::string& path, const std::string& problem);

}  // namespace texture
