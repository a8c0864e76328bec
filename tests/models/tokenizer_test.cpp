// CLIP tokenizer against tests/fixtures/reference/tokenizer/token_vectors.json: all 34 strings in
// every mode the file gives (OpenAI SimpleTokenizer, transformers SD2 and SD1 configurations),
// from the OpenAI gz vocabulary and from a Hugging Face vocab.json + merges.txt folder.
#include "models/tokenizer.h"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_util.h"
#include "support/test_support.h"

namespace texture::models {
namespace {

namespace fs = std::filesystem;
using Ids = std::vector<std::int64_t>;

fs::path vocab_gz() { return test::reference_dir() / "tokenizer/bpe_simple_vocab_16e6.txt.gz"; }

nlohmann::json vectors() {
  return nlohmann::json::parse(read_file_text(test::reference_dir() / "tokenizer/token_vectors.json"));
}

const ClipTokenizer& openai_tokenizer() {
  static const ClipTokenizer t = ClipTokenizer::load(vocab_gz().string());
  return t;
}

Ids with_specials(const Ids& ids) {
  Ids out{49406};
  out.insert(out.end(), ids.begin(), ids.end());
  out.push_back(49407);
  return out;
}

void check_all_modes(const ClipTokenizer& tok, const std::string& label) {
  const auto v = vectors();
  ASSERT_EQ(v["entries"].size(), 34u);
  for (const auto& e : v["entries"]) {
    const std::string text = e["text"];
    EXPECT_EQ(tok.encode(text, TokenizerMode::OpenAI), e["openai_ids"].get<Ids>()) << label << " openai: " << text;
    EXPECT_EQ(with_specials(tok.encode(text, TokenizerMode::OpenAI)), e["openai_ids_with_special"].get<Ids>());
    EXPECT_EQ(with_specials(tok.encode(text, TokenizerMode::HfSd2)), e["hf_sd2_ids_unpadded"].get<Ids>())
        << label << " sd2: " << text;
    EXPECT_EQ(with_specials(tok.encode(text, TokenizerMode::HfSd1)), e["hf_sd1_ids_unpadded"].get<Ids>())
        << label << " sd1: " << text;
    EXPECT_EQ(tok.tokenize_padded(text, TokenizerMode::HfSd2), e["hf_sd2_input_ids_77"].get<Ids>())
        << label << " sd2/77: " << text;
    EXPECT_EQ(tok.tokenize_padded(text, TokenizerMode::HfSd1), e["hf_sd1_input_ids_77"].get<Ids>())
        << label << " sd1/77: " << text;
  }
}

TEST(ClipTokenizer, AllVectorsFromOpenAIVocabulary) {
  EXPECT_EQ(openai_tokenizer().vocab_size(), 49408u);
  check_all_modes(openai_tokenizer(), "gz");
}

// Writes the Hugging Face files from the same vocabulary (as the SD tokenizer/ folders hold
// it) and checks the loader of that format gives the same ids.
TEST(ClipTokenizer, AllVectorsFromHuggingFaceFolder) {
  const fs::path dir = test::temp_dir("tokenizer_hf") / "tokenizer";
  fs::create_directories(dir);
  // Derived from the gz independently of the tokenizer's own code path, as the README defines
  // the SD tokenizer files: merges.txt = "#version: 0.2" + the 48894 merge lines; vocab.json =
  // the 256 byte symbols, the same with </w>, one entry per merge, the two specials.
  const auto& tok = openai_tokenizer();
  {
    const std::string cmd = "gzip -dc " + test::shell_quote(vocab_gz().string()) + " > " +
                            test::shell_quote((dir / "raw.txt").string());
    ASSERT_EQ(std::system(cmd.c_str()), 0);
  }
  std::ifstream raw(dir / "raw.txt");
  std::string line;
  std::getline(raw, line);  // the gz file's own first line
  std::vector<std::string> merges;
  while (merges.size() < 48894 && std::getline(raw, line)) merges.push_back(line);
  std::ofstream m(dir / "merges.txt");
  m << "#version: 0.2\n";
  for (const auto& l : merges) m << l << "\n";
  m.close();
  nlohmann::json vocab = nlohmann::json::object();
  std::vector<std::string> list;
  auto utf8 = [](unsigned c) {
    std::string s;
    if (c < 0x80) s += static_cast<char>(c);
    else if (c < 0x800) s += static_cast<char>(0xC0 | (c >> 6)), s += static_cast<char>(0x80 | (c & 0x3F));
    return s;
  };
  std::vector<unsigned> bs;
  for (unsigned b = '!'; b <= '~'; ++b) bs.push_back(b);
  for (unsigned b = 0xA1; b <= 0xAC; ++b) bs.push_back(b);
  for (unsigned b = 0xAE; b <= 0xFF; ++b) bs.push_back(b);
  unsigned n = 0;
  for (unsigned b = 0; b < 256; ++b)
    if (std::find(bs.begin(), bs.end(), b) == bs.end()) list.push_back(utf8(256 + n++));
  std::vector<std::string> head;
  for (unsigned b : bs) head.push_back(utf8(b));
  list.insert(list.begin(), head.begin(), head.end());
  for (std::size_t i = 0; i < 256; ++i) list.push_back(list[i] + "</w>");
  for (const auto& l : merges) list.push_back(l.substr(0, l.find(' ')) + l.substr(l.find(' ') + 1));
  list.push_back("<|startoftext|>");
  list.push_back("<|endoftext|>");
  for (std::size_t i = 0; i < list.size(); ++i) vocab[list[i]] = i;
  std::ofstream(dir / "vocab.json") << vocab.dump();
  // A diffusers model folder: the loader finds tokenizer/ inside it.
  const auto hf = ClipTokenizer::load(dir.parent_path().string());
  EXPECT_EQ(hf.vocab_size(), tok.vocab_size());
  check_all_modes(hf, "hf");
}

TEST(ClipTokenizer, TruncationKeepsStart75AndEnd) {
  std::string text;
  for (int i = 0; i < 100; ++i) text += "cat ";
  const auto cat = openai_tokenizer().encode("cat", TokenizerMode::HfSd2);
  ASSERT_EQ(cat.size(), 1u);
  const auto ids = openai_tokenizer().tokenize_padded(text, TokenizerMode::HfSd2);
  ASSERT_EQ(ids.size(), 77u);
  EXPECT_EQ(ids.front(), 49406);
  EXPECT_EQ(ids.back(), 49407);
  for (int i = 1; i <= 75; ++i) EXPECT_EQ(ids[i], cat[0]);
}

TEST(ClipTokenizer, BadVocabularyFilesAreErrors) {
  const fs::path dir = test::temp_dir("tokenizer_bad");
  EXPECT_THROW(ClipTokenizer::load((dir / "missing.txt.gz").string()), Error);
  EXPECT_THROW(ClipTokenizer::load(dir.string()), Error);  // empty folder
  std::ofstream(dir / "not.gz") << "plain text, not gzip\nline two\n";
  EXPECT_THROW(ClipTokenizer::load((dir / "not.gz").string()), Error);
  std::ofstream(dir / "vocab.json") << "[1, 2]";
  std::ofstream(dir / "merges.txt") << "#version: 0.2\na b\n";
  EXPECT_THROW(ClipTokenizer::load(dir.string()), Error);
  EXPECT_THROW(parse_tokenizer_mode("sd3"), Error);
}

}  // namespace
}  // namespace texture::models

namespace texture::models {
namespace {

// ftfy.fix_text repeats its fixes until the text stops changing (entities are unescaped each
// round unless the text held a literal '<'); OpenAI's basic_clean then applies
// html.unescape(html.unescape(.)). A multiply escaped entity therefore decodes fully.
TEST(ClipCleanText, MultiplyEscapedEntitiesDecodeAsFtfyAndBasicClean) {
  EXPECT_EQ(clip_clean_text("&amp;amp;", /*openai_unescape=*/false), "&");        // fix_text alone (transformers)
  EXPECT_EQ(clip_clean_text("&amp;amp;amp;amp;", /*openai_unescape=*/true), "&");  // more than basic_clean's two
  EXPECT_EQ(clip_clean_text("a &amp;lt;b&amp;gt; c", false), "a <b> c");
  // With a literal '<' ftfy leaves entities alone; basic_clean still unescapes twice.
  EXPECT_EQ(clip_clean_text("<b>&amp;amp;</b>", false), "<b>&amp;amp;</b>");
  EXPECT_EQ(clip_clean_text("<b>&amp;amp;amp;</b>", true), "<b>&amp;</b>");
}

}  // namespace
}  // namespace texture::models
