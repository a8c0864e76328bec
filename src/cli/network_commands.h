// The commands only texture-nn runs (they need libtorch), with the description --help shows.
// The torch-free `texture` lists them from this table, so it builds and links without texture-nn;
// each of these commands registers itself with its description from here, so a description is
// written once. FrontEnd.HelpListsEveryCommandOfTheNetworkBinary compares both binaries' --help:
// a network command missing here (or an entry with no command) fails it.
#pragma once

#include <cstdlib>
#include <string_view>

namespace texture::cli {

struct CommandEntry {
  const char* name;
  const char* description;
};

inline constexpr CommandEntry kNetworkCommands[] = {
    {"batch", "Texture many meshes: a manifest, on one machine or a Slurm cluster"},
    {"bench", "Measure the networks: seconds per call, GFLOP/s, peak RSS"},
    {"debug", "Verification tools: run one component on a fixture, inspect files"},
    {"demo", "Paint the bundled example mesh end to end (tiny random-weight models when no real weights are present)"},
    {"depth", "Estimate the depth of a photo (DPT, as depth2img conditions on it)"},
    {"edit", "Refine an existing texture by text, or repaint around scribbles"},
    {"learn", "Learn a textured mesh or a few photos as a concept for `paint --concept` (texture transfer)"},
    {"make-tiny-model", "Write a diffusers model folder (SD2 depth or inpainting layout) with random weights"},
    {"paint", "Paint a texture for a mesh from a text prompt (TEXTure)"},
    {"segment", "Cut the salient object out of a photo (U^2-Net mask)"},
};

// The table's description of network command `name`; a name not in the table is a programming
// error, caught by every test that starts texture-nn.
inline const char* network_command_description(std::string_view name) {
  for (const CommandEntry& c : kNetworkCommands)
    if (name == c.name) return c.description;
  std::abort();
}

}  // namespace texture::cli
