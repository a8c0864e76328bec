// Random-weight Stable Diffusion 2 model folders (make-tiny-model) and in-memory random models
// (bench): the tests and the demo need a complete diffusers folder without a download, and
// the benchmarks need the real SD2 sizes without one.
//
// "tiny": the sizes of the reference fixtures (UNet channels 32/32/64/64, 2/2/4/4 heads, cross
// attention 32; text encoder hidden 32, 2 layers) but a VAE with 4 blocks, so that the latent
// is 1/8 of the image as in SD2 and a pipeline sees SD2's shapes. "full": the published sizes
// of stabilityai/stable-diffusion-2-depth / -inpainting (config.json of those repositories);
// these are the only SD2 numbers in the code, and they describe files to write, not a model
// to assume when loading.
#pragma once

#include <cstdint>
#include <string>

#include "nn/diffusion/clip_text.h"
#include "nn/diffusion/unet.h"
#include "nn/diffusion/vae.h"

namespace texture::diffusion {

enum class ModelKind { Depth, Inpaint };
ModelKind parse_model_kind(const std::string& name);  // "depth" | "inpaint"

UNetConfig random_unet_config(ModelKind kind, bool full_size);
VAEConfig random_vae_config(bool full_size);
CLIPTextConfig random_text_config(bool full_size, std::int64_t tokenizer_vocab_size);

// Models with random weights (PyTorch's default initialisation, then norm weights 1+N(0,0.1)
// and biases N(0,0.05) as in the fixtures, so that no weight is trivially 0 or 1; embedding
// tables N(0,0.02)) allocated directly in `dtype`.
UNet2DConditionModel random_unet(const UNetConfig& c, c10::ScalarType dtype, std::uint64_t seed);
AutoencoderKL random_vae(const VAEConfig& c, c10::ScalarType dtype, std::uint64_t seed);
// The fixture-style perturbation above, on a module init_random_weights has initialised.
void finish_random_init(torch::nn::Module& m, std::uint64_t seed);
CLIPTextModel random_text_encoder(const CLIPTextConfig& c, c10::ScalarType dtype, std::uint64_t seed);

// The tiny byte-level BPE vocabulary: the 256 byte symbols (GPT-2 / CLIP byte-to-unicode
// order, so "!" is id 0 as in CLIP), the same 256 with "</w>", a few merges, then
// <|startoftext|> and <|endoftext|>. Written as vocab.json + merges.txt (+ the tokenizer
// configs of the SD2 repositories, pad token "!").
struct TinyVocabulary {
  std::vector<std::string> tokens;                            // id -> token
  std::vector<std::pair<std::string, std::string>> merges;  // in rank order
};
// `pad_to` > 0: unused filler tokens before the two special ones, up to `pad_to` tokens, so that
// a full-size model's tokenizer has the 49408 rows of its text encoder (training appends the
// new tokens after the last id, as in the reference) with the specials at CLIP's 49406 / 49407.
// The fillers are never produced by the merges, so tokenization is unchanged.
TinyVocabulary tiny_vocabulary(std::size_t pad_to = 0);
void write_tokenizer_folder(const std::string& dir, const TinyVocabulary& v);

struct MakeModelOptions {
  ModelKind kind = ModelKind::Depth;
  bool full_size = false;
  std::uint64_t seed = 0;
};
// Writes OUT_DIR/{model_index.json, unet/, vae/, text_encoder/, tokenizer/, scheduler/}
// (tiny: float32 weights; full size: float16, like the published fp16 variants). Each file
// is written atomically; an existing folder is overwritten component by component.
void make_random_model(const std::string& out_dir, const MakeModelOptions& o);

}  // namespace texture::diffusion
