// The command line's side of a run's state: which flags the user typed and the command line
// RUN/run.json records. The rules of what a `--resume RUN` or an edit takes from a run are the
// pipeline's (pipeline/run_plan.h), the same for the library.
#pragma once

#include <string>
#include <vector>

#include "pipeline/run_plan.h"

namespace CLI {
class App;
}

namespace texture::cli {

// `texture edit` exits with this code when it could apply no edit at all (the
// scribble equals the texture, or no view sees an edited texel at z-normal >=
// trimap.edit_min_z): the output, if any, equals the input.
inline constexpr int kExitNothingEdited = 3;

// The options the user typed, by long name without dashes ("depth-model",
// "seed"), positional ones by name ("mesh").
using GivenFlags = GivenSettings;
GivenFlags flags_given(const CLI::App& cmd);
// "texture CMD ARGS..." as parsed (for the record; values of list options keep
// their text).
std::vector<std::string> command_line_of(const CLI::App& cmd);

}  // namespace texture::cli
