// `texture tokenize --vocab FILE|DIR [--pad sd2|sd1] [--mode hf|openai] [--json] TEXT`: the 77
// CLIP token ids a Stable Diffusion pipeline would feed its text encoder.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <memory>
#include <string>

#include "cli/registry.h"
#include "core/error.h"
#include "models/tokenizer.h"

namespace texture::cli {
namespace {

struct TokenizeArgs {
  std::string vocab, pad = "sd2", mode = "hf", text;
  bool json = false;
  int max_length = 77;
};

void setup_tokenize(CLI::App& app) {
  auto args = std::make_shared<TokenizeArgs>();
  auto* cmd = app.add_subcommand("tokenize", "Print the CLIP token ids of a prompt (77, padded)");
  cmd->add_option("--vocab", args->vocab,
                  "bpe_simple_vocab_16e6.txt.gz, or a folder with vocab.json + merges.txt (or tokenizer/)")
      ->required();
  cmd->add_option("--pad", args->pad, "sd2: pad with '!' = 0 (and split '!' as transformers does); "
                                      "sd1: pad with <|endoftext|> = 49407")
      ->check(CLI::IsMember({"sd2", "sd1"}));
  cmd->add_option("--mode", args->mode, "hf: transformers CLIPTokenizer (diffusers parity); "
                                        "openai: OpenAI's SimpleTokenizer (no '!' quirk)")
      ->check(CLI::IsMember({"hf", "openai"}));
  cmd->add_option("--max-length", args->max_length, "padded length")->check(CLI::Range(2, 100000));
  cmd->add_flag("--json", args->json, "print a JSON array");
  cmd->add_option("text", args->text, "the prompt")->required();
  cmd->callback([args] {
    if (args->mode == "openai" && args->pad == "sd1") fail("--mode openai pads with 0; --pad sd1 does not apply");
    const auto tok = models::ClipTokenizer::load(args->vocab);
    const auto mode = args->mode == "openai" ? models::TokenizerMode::OpenAI
                                             : models::parse_tokenizer_mode(args->pad);
    const auto ids = tok.tokenize_padded(args->text, mode, args->max_length);
    std::string out = args->json ? "[" : "";
    for (std::size_t i = 0; i < ids.size(); ++i) out += (i ? (args->json ? ", " : " ") : "") + std::to_string(ids[i]);
    out += args->json ? "]" : "";
    std::printf("%s\n", out.c_str());
  });
}

TEXTURE_COMMAND("tokenize", setup_tokenize);

}  // namespace
}  // namespace texture::cli
