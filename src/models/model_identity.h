// Which model a run or a concept used, recorded so that a later command can
// find the same model again and tell it from another one: the spec the user
// gave (folder or repo id), the folder it resolved to, and a fingerprint of its
// weights. No libtorch: only file headers.
//
// The fingerprint hashes, for every *.safetensors file under the model folder
// (sorted by relative path, names included): the 8-byte header length, the JSON
// header (names, dtypes, shapes, offsets) and the first and last 64 KiB of the
// tensor data. Headers alone tell apart architectures and layouts, but not two
// models of one architecture (a fine-tune of SD2-depth has SD2-depth's header
// byte for byte); the data samples do, at the cost of reading 128 KiB per file
// instead of gigabytes.
#pragma once

#include <optional>
#include <string>

namespace texture::models {

struct ModelIdentity {
  std::string spec;          // as given: a folder or ORG/NAME[@REV]
  std::string folder;        // the resolved folder, absolute and canonical
  std::string weights_hash;  // "fnv1a64:..." as above; "" = unknown (an old record)
};

// Resolves `spec` (resolve_model_location) and fingerprints the folder. Error
// when it cannot.
ModelIdentity identify_model(const std::string& spec);
std::string model_weights_hash(const std::string& folder);

// True when `a` and `b` name the same weights: equal fingerprints, or (either
// fingerprint unknown) the same resolved folder.
bool same_model(const ModelIdentity& a, const ModelIdentity& b);

// The recorded model where it is now: its folder when that still holds the same
// weights, else its spec resolved again (a repo id in this machine's cache)
// when that does. nullopt when neither does.
std::optional<ModelIdentity> locate_recorded_model(const ModelIdentity& recorded);

// A concept folder's record of its base model (concept.json keys base_model,
// base_model_folder, base_model_weights_hash). weights_hash is empty for
// concepts learnt before the record existed. Error when concept.json is missing
// or not JSON.
ModelIdentity concept_base_model(const std::string& concept_dir);

// The depth model to paint a concept with. `given` is --depth-model when the
// user passed it. A concept with a record: `given` must hold the same weights
// (else an Error naming both), and without `given` the recorded model is
// located (Error when it is not on this machine). An old concept without the
// record: `given`, else `fallback` (the command's default), as before.
std::string depth_model_for_concept(const std::string& concept_dir, const std::optional<std::string>& given,
                                    const std::string& fallback);

}  // namespace texture::models
