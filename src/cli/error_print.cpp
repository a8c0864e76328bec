#include "cli/error_print.h"

#include <cstdio>

namespace texture::cli {

std::string one_line_error(const std::string& what) {
  size_t start = 0;
  while (start < what.size() && (what[start] == '\n' || what[start] == '\r' || what[start] == ' ')) ++start;
  size_t end = what.find('\n', start);
  std::string line = what.substr(start, end == std::string::npos ? std::string::npos : end - start);
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.empty()) line = "unknown error";
  if (end != std::string::npos && what.find_first_not_of("\r\n ", end) != std::string::npos)
    line += " (run with --verbose for the full message)";
  return line;
}

int print_error(const std::exception& e, bool verbose) {
  if (verbose) {
    std::fprintf(stderr, "error: %s\n", e.what());
  } else {
    std::fprintf(stderr, "error: %s\n", one_line_error(e.what()).c_str());
  }
  return 1;
}

}  // namespace texture::cli
