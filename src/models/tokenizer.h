// CLIP byte-level BPE tokenizer, as Stable Diffusion uses it. Reads either OpenAI's merges file
// (bpe_simple_vocab_16e6.txt.gz) or a Hugging Face tokenizer folder (vocab.json + merges.txt).
// No libtorch here: ids are plain int64 vectors.
//
// Three behaviours (see tests/fixtures/reference/README.md, "tokenizer/"):
//   HfSd2  transformers CLIPTokenizer as configured for stabilityai/stable-diffusion-2*: pad
//          token "!" (id 0), so every "!" in the text is split out and becomes id 0 (diffusers
//          parity; the default).
//   HfSd1  the SD 1.x tokenizer: pad with <|endoftext|> (49407), "!" goes through BPE.
//   OpenAI OpenAI's SimpleTokenizer / clip.tokenize (what OpenCLIP trained SD2 with): HTML
//          entities unescaped twice more, "!" through BPE, pad with 0.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace texture::models {

enum class TokenizerMode { HfSd2, HfSd1, OpenAI };
TokenizerMode parse_tokenizer_mode(const std::string& name);  // "sd2" | "sd1" | "openai"
// The mode a diffusers tokenizer/ folder is configured for: HfSd1 when its
// special_tokens_map.json pads with <|endoftext|>, else HfSd2 (SD2 pads with "!").
TokenizerMode tokenizer_mode_of_folder(const std::string& tokenizer_dir);

class ClipTokenizer {
 public:
  // `path`: a .gz merges file (OpenAI), or a folder holding vocab.json + merges.txt, or a
  // diffusers model folder with a tokenizer/ subfolder. Throws Error on anything else.
  static ClipTokenizer load(const std::string& path);
  static ClipTokenizer from_openai_gz(const std::string& gz_path);
  static ClipTokenizer from_hf_files(const std::string& vocab_json, const std::string& merges_txt);

  // The ids of `text` without start/end tokens (OpenAI's SimpleTokenizer.encode for OpenAI,
  // the unpadded transformers ids without the two specials for the Hf modes).
  std::vector<std::int64_t> encode(const std::string& text, TokenizerMode mode) const;
  // What the pipelines feed the text encoder: [start, first max_length-2 ids, end, pad...],
  // exactly max_length long.
  std::vector<std::int64_t> tokenize_padded(const std::string& text, TokenizerMode mode,
                                            int max_length = 77) const;

  std::int64_t start_id() const { return start_id_; }
  std::int64_t end_id() const { return end_id_; }
  std::int64_t pad_id(TokenizerMode mode) const;
  // The BPE vocabulary plus the added tokens.
  std::size_t vocab_size() const { return vocab_.size() + added_.size(); }

  // transformers' add_tokens: `token` (e.g. "<front>", a concept's learned token) gets id
  // vocab_size() and is matched in the raw text as one whole token before cleaning and BPE,
  // in every mode. Matching ignores ASCII case, as the text is lower-cased anyway. Adding a
  // token again returns its id; a token the BPE vocabulary already has, or one that is empty
  // or contains whitespace, is an Error.
  std::int64_t add_token(const std::string& token);

 private:
  ClipTokenizer() = default;
  void init(std::vector<std::pair<std::string, std::string>> merges, std::unordered_map<std::string, std::int64_t> vocab,
            const std::string& source);
  void bpe_append(const std::string& pretoken, std::vector<std::int64_t>& out) const;
  void encode_clean(const std::string& cleaned, std::vector<std::int64_t>& out) const;

  std::unordered_map<std::string, std::int64_t> vocab_;
  std::vector<std::pair<std::string, std::int64_t>> added_;  // lower-cased token, id
  std::unordered_map<std::string, int> merge_rank_;  // "a b" -> rank
  std::int64_t start_id_ = 49406, end_id_ = 49407, bang_id_ = 0;
  std::string source_;
};

// The text cleaning both libraries apply before splitting (exposed for tests): the basic
// ftfy.fix_text repairs, optionally html.unescape twice (OpenAI), whitespace collapsed to
// single spaces and stripped, then Unicode lower case.
std::string clip_clean_text(const std::string& text, bool openai_unescape);

}  // namespace texture::models
