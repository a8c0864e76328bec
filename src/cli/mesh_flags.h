// Flags shared by every command that loads a mesh.
#pragma once

#include <CLI/CLI.hpp>

namespace texture::cli {

// --allow-external-files: glTF buffers and images outside the model's folder (absolute paths,
// file: URIs, ../, links leading out) are refused unless the user trusts the file.
inline void add_allow_external_files(CLI::App& cmd, bool& allow) {
  cmd.add_flag("--allow-external-files", allow,
               "Let a glTF file read buffers / images outside its folder (absolute paths, file: URIs, ../); "
               "only for files you trust");
}

}  // namespace texture::cli
