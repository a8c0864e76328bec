// How the CLI reports a failure: one line "error: ..." on stderr (scripts and the tests rely on
// it). Messages from libraries can be longer: libtorch's c10::Error appends "Exception raised
// from ..." and a stack trace. Their first line is kept; `--verbose` prints the whole text.
#pragma once

#include <exception>
#include <string>

namespace texture::cli {

// `what` reduced to its first non-empty line, with a hint when lines were dropped.
std::string one_line_error(const std::string& what);

// Prints `e` as the CLI's error ("error: ..."; the full text when `verbose`), returns the exit code 1.
int print_error(const std::exception& e, bool verbose);

}  // namespace texture::cli
