#include "cli/run_state.h"

#include <CLI/CLI.hpp>

namespace texture::cli {
namespace {

std::string option_name(const CLI::Option& opt) {
  if (!opt.get_lnames().empty()) return opt.get_lnames().front();
  if (opt.get_positional()) return opt.get_name(true);
  return opt.get_snames().empty() ? opt.get_name() : opt.get_snames().front();
}

}  // namespace

GivenFlags flags_given(const CLI::App& cmd) {
  GivenFlags given;
  for (const CLI::Option* opt : cmd.get_options())
    if (opt->count() > 0) given.insert(option_name(*opt));
  return given;
}

std::vector<std::string> command_line_of(const CLI::App& cmd) {
  std::vector<std::string> line = {"texture", cmd.get_name()};
  for (const CLI::Option* opt : cmd.get_options()) {
    if (opt->count() == 0) continue;
    if (opt->get_positional()) {
      for (const auto& v : opt->results()) line.push_back(v);
    } else if (opt->get_expected_max() == 0) {  // a flag: recorded as typed, without its "true"
      for (std::size_t i = 0; i < opt->count(); ++i) line.push_back("--" + option_name(*opt));
    } else {
      for (const auto& v : opt->results()) {
        line.push_back("--" + option_name(*opt));
        line.push_back(v);
      }
    }
  }
  return line;
}

}  // namespace texture::cli
