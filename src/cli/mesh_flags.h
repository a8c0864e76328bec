// Flags shared by every command that loads a mesh.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace texture::cli {

// --allow-external-files: glTF buffers and images outside the model's folder (absolute paths,
// file: URIs, ../, links leading out) are refused unless the user trusts the file.
inline void add_allow_external_files(CLI::App& cmd, bool& allow) {
  cmd.add_flag("--allow-external-files", allow,
               "Let a glTF file read buffers / images outside its folder (absolute paths, file: URIs, ../); "
               "only for files you trust");
}

// --up: the file's up axis; a Z-up asset is rotated so that +Z becomes +Y (io/mesh_io.h).
inline void add_up_axis(CLI::App& cmd, std::string& up) {
  cmd.add_option("--up", up, "Up axis of the file: y (default) or z (rotated to Y-up)")
      ->check(CLI::IsMember({"y", "z"}));
}

}  // namespace texture::cli
