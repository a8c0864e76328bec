// `texture debug inspect FILE` and the diffusion fixture runners of `texture debug run`
// (text-encoder, scheduler, depth2img, img2img-step). The runners live in
// diffusion/debug_runners.h so this file stays free of libtorch headers.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "cli/debug_registry.h"
#include "io/safetensors.h"

namespace texture::cli {
namespace {

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

void setup_inspect(CLI::App& debug) {
  auto* cmd = debug.add_subcommand("inspect", "List the tensors of a .safetensors file (name, dtype, shape)");
  auto path = std::make_shared<std::string>();
  cmd->add_option("file", *path, "FILE.safetensors")->required();
  cmd->callback([path] {
    const auto file = SafetensorsFile::open(*path);
    std::int64_t elements = 0;
    std::size_t bytes = 0;
    for (const auto& [key, value] : file->metadata()) std::printf("# %s: %s\n", key.c_str(), value.c_str());
    for (const auto& t : file->tensors()) {
      std::printf("%s\t%s\t%s\n", t.name.c_str(), dtype_name(t.dtype), shape_text(t.shape).c_str());
      elements += t.numel();
      bytes += t.nbytes;
    }
    std::printf("# %zu tensors, %lld elements, %zu bytes\n", file->tensors().size(),
                static_cast<long long>(elements), bytes);
  });
}

TEXTURE_DEBUG_COMMAND("inspect", setup_inspect);

}  // namespace
}  // namespace texture::cli
