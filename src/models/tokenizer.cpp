#include "models/tokenizer.h"

#include <cctype>
#include <filesystem>
#include <limits>
#include <zlib.h>

#include <nlohmann/json.hpp>
#include <unicode/locid.h>
#include <unicode/normalizer2.h>
#include <unicode/uchar.h>
#include <unicode/unistr.h>

#include "core/error.h"
#include "core/file_util.h"

namespace texture::models {
namespace {

namespace fs = std::filesystem;

// Both libraries keep exactly this many merges (49152 - 256 - 2 + 1 - 1 = 48894).
constexpr std::size_t kMergeLines = 49152 - 256 - 2;
const std::string kStartToken = "<|startoftext|>";
const std::string kEndToken = "<|endoftext|>";

// ---------------------------------------------------------------------------------------------
// UTF-8 <-> UTF-32 via ICU (invalid UTF-8 becomes U+FFFD, as a lenient decoder would).

std::u32string to_u32(const std::string& s) {
  const icu::UnicodeString us = icu::UnicodeString::fromUTF8(icu::StringPiece(s.data(), static_cast<int32_t>(s.size())));
  std::u32string out(static_cast<std::size_t>(us.countChar32()), U'\0');
  UErrorCode err = U_ZERO_ERROR;
  us.toUTF32(reinterpret_cast<UChar32*>(out.data()), static_cast<int32_t>(out.size()), err);
  return out;
}

std::string to_utf8(const std::u32string& s) {
  const icu::UnicodeString us =
      icu::UnicodeString::fromUTF32(reinterpret_cast<const UChar32*>(s.data()), static_cast<int32_t>(s.size()));
  std::string out;
  us.toUTF8String(out);
  return out;
}

std::string code_point_utf8(char32_t c) { return to_utf8(std::u32string(1, c)); }

// Python's str.isspace / regex \s: Unicode White_Space plus the ASCII separators 0x1C-0x1F.
bool is_space(char32_t c) { return u_isUWhiteSpace(static_cast<UChar32>(c)) || (c >= 0x1C && c <= 0x1F); }
bool is_letter(char32_t c) { return (U_GET_GC_MASK(static_cast<UChar32>(c)) & U_GC_L_MASK) != 0; }
bool is_number(char32_t c) { return (U_GET_GC_MASK(static_cast<UChar32>(c)) & U_GC_N_MASK) != 0; }

// ---------------------------------------------------------------------------------------------
// The basic repairs of ftfy.fix_text (ftfy 6 defaults) that change real prompts: UTF-8 read as
// Windows-1252 / Latin-1 ("cafÃ©" -> "café"), HTML entities when the text has no '<', control
// characters, curly quotes, Latin ligatures, full-width ASCII, then NFC. ftfy itself is a
// Python library with no C++ counterpart, so these few rules are written here.

// Windows-1252 bytes 0x80-0x9F and the characters they decode to (undefined bytes omitted).
constexpr std::pair<char32_t, unsigned char> kCp1252[] = {
    {0x20AC, 0x80}, {0x201A, 0x82}, {0x0192, 0x83}, {0x201E, 0x84}, {0x2026, 0x85}, {0x2020, 0x86},
    {0x2021, 0x87}, {0x02C6, 0x88}, {0x2030, 0x89}, {0x0160, 0x8A}, {0x2039, 0x8B}, {0x0152, 0x8C},
    {0x017D, 0x8E}, {0x2018, 0x91}, {0x2019, 0x92}, {0x201C, 0x93}, {0x201D, 0x94}, {0x2022, 0x95},
    {0x2013, 0x96}, {0x2014, 0x97}, {0x02DC, 0x98}, {0x2122, 0x99}, {0x0161, 0x9A}, {0x203A, 0x9B},
    {0x0153, 0x9C}, {0x017E, 0x9E}, {0x0178, 0x9F}};

// The byte a character would have been in Windows-1252 / Latin-1, or -1.
int mojibake_byte(char32_t c) {
  if (c < 0x100) return static_cast<int>(c);
  for (const auto& [ch, b] : kCp1252)
    if (ch == c) return b;
  return -1;
}

std::u32string fix_mojibake(const std::u32string& s) {
  std::u32string out;
  for (std::size_t i = 0; i < s.size();) {
    const int lead = mojibake_byte(s[i]);
    int extra = 0;
    char32_t cp = 0;
    if (lead >= 0xC2 && lead <= 0xDF) extra = 1, cp = lead & 0x1F;
    else if (lead >= 0xE0 && lead <= 0xEF) extra = 2, cp = lead & 0x0F;
    else if (lead >= 0xF0 && lead <= 0xF4) extra = 3, cp = lead & 0x07;
    bool ok = extra > 0;
    for (int k = 1; ok && k <= extra; ++k) {
      if (i + k >= s.size()) {
        ok = false;
        break;
      }
      const int b = mojibake_byte(s[i + k]);
      if (b < 0x80 || b > 0xBF) ok = false;
      else cp = (cp << 6) | static_cast<char32_t>(b & 0x3F);
    }
    // Reject overlong forms, surrogates and out-of-range values: those were never UTF-8.
    const char32_t min_cp = extra == 1 ? 0x80 : extra == 2 ? 0x800 : 0x10000;
    if (ok && cp >= min_cp && cp <= 0x10FFFF && !(cp >= 0xD800 && cp <= 0xDFFF)) {
      out.push_back(cp);
      i += static_cast<std::size_t>(extra) + 1;
    } else {
      out.push_back(s[i]);
      ++i;
    }
  }
  return out;
}

struct Entity {
  const char* name;
  char32_t value;
  bool legacy;  // HTML5 also accepts it without the trailing ';'
};
// The common named entities (Python's html5 table has 2231; prompts use these).
constexpr Entity kEntities[] = {
    {"amp", '&', true},         {"lt", '<', true},          {"gt", '>', true},         {"quot", '"', true},
    {"apos", '\'', false},      {"nbsp", 0xA0, true},       {"copy", 0xA9, true},      {"reg", 0xAE, true},
    {"deg", 0xB0, true},        {"middot", 0xB7, true},     {"laquo", 0xAB, true},     {"raquo", 0xBB, true},
    {"times", 0xD7, true},      {"eacute", 0xE9, true},     {"egrave", 0xE8, true},    {"agrave", 0xE0, true},
    {"aacute", 0xE1, true},     {"ccedil", 0xE7, true},     {"uuml", 0xFC, true},      {"ouml", 0xF6, true},
    {"auml", 0xE4, true},       {"iuml", 0xEF, true},       {"ntilde", 0xF1, true},    {"szlig", 0xDF, true},
    {"pound", 0xA3, true},      {"yen", 0xA5, true},        {"cent", 0xA2, true},      {"sect", 0xA7, true},
    {"euro", 0x20AC, false},    {"hellip", 0x2026, false},  {"mdash", 0x2014, false},  {"ndash", 0x2013, false},
    {"lsquo", 0x2018, false},   {"rsquo", 0x2019, false},   {"ldquo", 0x201C, false},  {"rdquo", 0x201D, false},
    {"trade", 0x2122, false},   {"bull", 0x2022, false},
};

bool is_name_char(char32_t c) { return !(c == '\t' || c == '\n' || c == '\f' || c == ' ' || c == '<' || c == '&' || c == '#' || c == ';'); }

char32_t numeric_entity(std::uint64_t n) {
  if (n >= 0x80 && n <= 0x9F) {
    for (const auto& [ch, b] : kCp1252)
      if (b == n) return ch;
  }
  if (n == 0 || n > 0x10FFFF || (n >= 0xD800 && n <= 0xDFFF)) return 0xFFFD;
  return static_cast<char32_t>(n);
}

// html.unescape (Python) when `python_rules`; ftfy's stricter form (';' required) otherwise.
std::u32string unescape_html(const std::u32string& s, bool python_rules) {
  std::u32string out;
  for (std::size_t i = 0; i < s.size();) {
    if (s[i] != '&') {
      out.push_back(s[i++]);
      continue;
    }
    std::size_t j = i + 1;
    if (j < s.size() && s[j] == '#') {
      ++j;
      const bool hex = j < s.size() && (s[j] == 'x' || s[j] == 'X');
      if (hex) ++j;
      std::uint64_t n = 0;
      const std::size_t digits_begin = j;
      while (j < s.size() && j - digits_begin < 12 &&
             (hex ? std::isxdigit(static_cast<int>(s[j] < 128 ? s[j] : 0)) : (s[j] >= '0' && s[j] <= '9'))) {
        const char32_t c = s[j];
        n = n * (hex ? 16 : 10) + (c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10);
        ++j;
      }
      const bool semicolon = j < s.size() && s[j] == ';';
      if (j > digits_begin && (semicolon || python_rules)) {
        out.push_back(numeric_entity(n));
        i = j + (semicolon ? 1 : 0);
        continue;
      }
      out.push_back(s[i++]);
      continue;
    }
    std::size_t k = j;
    while (k < s.size() && k - j < 32 && is_name_char(s[k])) ++k;
    const std::string name = to_utf8(s.substr(j, k - j));
    const bool semicolon = k < s.size() && s[k] == ';';
    bool done = false;
    if (semicolon) {
      for (const auto& e : kEntities)
        if (name == e.name) {
          out.push_back(e.value);
          i = k + 1;
          done = true;
          break;
        }
    }
    if (!done && python_rules) {  // longest legacy prefix, e.g. "&ampx" -> "&x"
      for (std::size_t len = name.size(); len > 0 && !done; --len)
        for (const auto& e : kEntities)
          if (e.legacy && name.compare(0, len, e.name) == 0 && std::string(e.name).size() == len) {
            out.push_back(e.value);
            i = j + len;
            done = true;
            break;
          }
    }
    if (!done) out.push_back(s[i++]);
  }
  return out;
}

bool is_control_to_remove(char32_t c) {
  return c <= 0x08 || c == 0x0B || (c >= 0x0E && c <= 0x1F) || c == 0x7F || (c >= 0x206A && c <= 0x206F) ||
         c == 0xFEFF || (c >= 0xFFF9 && c <= 0xFFFC) || (c >= 0xE0000 && c <= 0xE007F);
}

// One round of ftfy's fixes, in its order: HTML entities, encoding, characters, NFC.
std::u32string ftfy_round(const std::u32string& input, bool unescape) {
  std::u32string s = unescape ? unescape_html(input, /*python_rules=*/false) : input;
  s = fix_mojibake(s);
  std::u32string out;
  for (char32_t c : s) {
    if (is_control_to_remove(c)) continue;
    if (c == 0x02BC || (c >= 0x2018 && c <= 0x201B)) c = '\'';
    else if (c >= 0x201C && c <= 0x201F) c = '"';
    else if (c >= 0xFF01 && c <= 0xFF5E) c -= 0xFEE0;  // full-width ASCII
    else if (c == 0x3000) c = ' ';
    switch (c) {  // Latin ligatures
      case 0xFB00: out += U"ff"; continue;
      case 0xFB01: out += U"fi"; continue;
      case 0xFB02: out += U"fl"; continue;
      case 0xFB03: out += U"ffi"; continue;
      case 0xFB04: out += U"ffl"; continue;
      case 0xFB05: case 0xFB06: out += U"st"; continue;
      case 0x0132: out += U"IJ"; continue;
      case 0x0133: out += U"ij"; continue;
      default: out.push_back(c);
    }
  }
  // NFC, ftfy's final normalisation.
  UErrorCode err = U_ZERO_ERROR;
  const icu::Normalizer2* nfc = icu::Normalizer2::getNFCInstance(err);
  if (U_FAILURE(err)) fail("tokenizer: ICU NFC normaliser unavailable");
  const icu::UnicodeString us =
      icu::UnicodeString::fromUTF32(reinterpret_cast<const UChar32*>(out.data()), static_cast<int32_t>(out.size()));
  const icu::UnicodeString normalized = nfc->normalize(us, err);
  if (U_FAILURE(err)) fail("tokenizer: NFC normalisation failed");
  std::string utf8;
  normalized.toUTF8String(utf8);
  return to_u32(utf8);
}

// ftfy.fix_text: whether to unescape is decided once, on the text as given (not when it holds a
// literal '<'), then the fixes repeat until the text stops changing, so a multiply escaped
// entity ("&amp;amp;") decodes fully.
std::u32string ftfy_basic(const std::u32string& input) {
  const bool unescape = input.find(U'<') == std::u32string::npos;
  std::u32string s = input;
  for (int round = 0; round < 64; ++round) {  // a bound only: real text settles in two or three rounds
    std::u32string next = ftfy_round(s, unescape);
    if (next == s) break;
    s = std::move(next);
  }
  return s;
}

std::u32string whitespace_clean(const std::u32string& s) {
  std::u32string out;
  bool pending_space = false;
  for (char32_t c : s) {
    if (is_space(c)) {
      pending_space = !out.empty();
      continue;
    }
    if (pending_space) out.push_back(' ');
    pending_space = false;
    out.push_back(c);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// CLIP's pre-tokeniser. The original is the Python `regex` pattern
//   <\|startoftext\|>|<\|endoftext\|>|'s|'t|'re|'ve|'m|'ll|'d|[\p{L}]+|[\p{N}]|[^\s\p{L}\p{N}]+
// (IGNORECASE, applied to lower-cased text). std::regex has no \p{L} / \p{N} classes, so the
// alternation is written out here: at each position the first alternative that matches wins
// (not the longest), and unmatched characters (whitespace) are skipped, as findall does.
std::vector<std::u32string> pretokenize(const std::u32string& s) {
  static const std::u32string kSpecials[] = {U"<|startoftext|>", U"<|endoftext|>"};
  static const std::u32string kContractions[] = {U"'s", U"'t", U"'re", U"'ve", U"'m", U"'ll", U"'d"};
  std::vector<std::u32string> out;
  std::size_t i = 0;
  auto starts_with = [&](const std::u32string& p) { return s.compare(i, p.size(), p) == 0; };
  while (i < s.size()) {
    bool matched = false;
    for (const auto* group : {kSpecials, kContractions}) {
      const std::size_t n = group == kSpecials ? 2 : 7;
      for (std::size_t g = 0; g < n && !matched; ++g)
        if (starts_with(group[g])) {
          out.push_back(group[g]);
          i += group[g].size();
          matched = true;
        }
      if (matched) break;
    }
    if (matched) continue;
    const char32_t c = s[i];
    std::size_t j = i + 1;
    if (is_letter(c)) {
      while (j < s.size() && is_letter(s[j])) ++j;
    } else if (is_number(c)) {
      // a single number character
    } else if (!is_space(c)) {
      while (j < s.size() && !is_space(s[j]) && !is_letter(s[j]) && !is_number(s[j])) ++j;
    } else {
      ++i;
      continue;
    }
    out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

// GPT-2 / CLIP bytes_to_unicode: printable bytes map to themselves, the rest to 256 + n, so
// every byte is one visible symbol. Returned in the library's order (the vocabulary's first
// 256 entries).
std::vector<std::pair<unsigned, char32_t>> bytes_to_unicode() {
  std::vector<std::pair<unsigned, char32_t>> table;
  std::vector<bool> printable(256, false);
  for (unsigned b = '!'; b <= '~'; ++b) printable[b] = true;
  for (unsigned b = 0xA1; b <= 0xAC; ++b) printable[b] = true;
  for (unsigned b = 0xAE; b <= 0xFF; ++b) printable[b] = true;
  for (unsigned b = 0; b < 256; ++b)
    if (printable[b]) table.emplace_back(b, static_cast<char32_t>(b));
  unsigned n = 0;
  for (unsigned b = 0; b < 256; ++b)
    if (!printable[b]) table.emplace_back(b, static_cast<char32_t>(256 + n++));
  return table;
}

const std::vector<std::string>& byte_symbols() {
  static const std::vector<std::string> symbols = [] {
    std::vector<std::string> s(256);
    for (const auto& [b, c] : bytes_to_unicode()) s[b] = code_point_utf8(c);
    return s;
  }();
  return symbols;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (true) {
    const std::size_t nl = text.find('\n', start);
    lines.push_back(text.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return lines;
}

// Python's `lines[1:kMergeLines + 1]`, each "a b" -> (a, b).
std::vector<std::pair<std::string, std::string>> parse_merges(const std::vector<std::string>& lines,
                                                              const std::string& path) {
  std::vector<std::pair<std::string, std::string>> merges;
  for (std::size_t i = 1; i < lines.size() && i <= kMergeLines; ++i) {
    std::string line = lines[i];
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t sp = line.find(' ');
    if (sp == std::string::npos || sp == 0 || sp + 1 >= line.size() || line.find(' ', sp + 1) != std::string::npos)
      fail_file(path, "line " + std::to_string(i + 1) + " is not a BPE merge 'a b'");
    merges.emplace_back(line.substr(0, sp), line.substr(sp + 1));
  }
  if (merges.empty()) fail_file(path, "no BPE merges");
  return merges;
}

std::string read_gz(const std::string& path) {
  require_regular_file(path);
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) fail_file(path, "cannot open");
  std::string out;
  char buf[1 << 16];
  constexpr std::size_t kMaxBytes = 64u << 20;  // the real file inflates to ~1.6 MB
  while (true) {
    const int n = gzread(f, buf, sizeof(buf));
    if (n < 0) {
      gzclose(f);
      fail_file(path, "not a valid gzip file");
    }
    if (n == 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.size() > kMaxBytes) {
      gzclose(f);
      fail_file(path, "decompresses to more than 64 MB: not a CLIP vocabulary");
    }
  }
  gzclose(f);
  return out;
}

}  // namespace

TokenizerMode parse_tokenizer_mode(const std::string& name) {
  if (name == "sd2") return TokenizerMode::HfSd2;
  if (name == "sd1") return TokenizerMode::HfSd1;
  if (name == "openai") return TokenizerMode::OpenAI;
  fail("tokenizer mode '" + name + "': expected sd2, sd1 or openai");
}

TokenizerMode tokenizer_mode_of_folder(const std::string& tokenizer_dir) {
  const fs::path map = fs::path(tokenizer_dir) / "special_tokens_map.json";
  std::error_code ec;
  if (!fs::exists(map, ec)) return TokenizerMode::HfSd2;
  try {
    const auto j = nlohmann::json::parse(read_file_text(map));
    const auto pad = j.value("pad_token", nlohmann::json());
    const std::string text = pad.is_object() ? pad.value("content", "") : (pad.is_string() ? pad.get<std::string>() : "");
    return text == kEndToken ? TokenizerMode::HfSd1 : TokenizerMode::HfSd2;
  } catch (const nlohmann::json::exception& e) {
    fail_file(map.string(), std::string("not valid JSON: ") + e.what());
  }
}

std::string clip_clean_text(const std::string& text, bool openai_unescape) {
  std::u32string s = ftfy_basic(to_u32(text));
  if (openai_unescape) s = unescape_html(unescape_html(s, true), true);
  s = whitespace_clean(s);
  // Full Unicode lower case (Python's str.lower: "Σ" at a word end becomes "ς", etc.).
  icu::UnicodeString us =
      icu::UnicodeString::fromUTF32(reinterpret_cast<const UChar32*>(s.data()), static_cast<int32_t>(s.size()));
  us.toLower(icu::Locale::getRoot());
  std::string out;
  us.toUTF8String(out);
  return out;
}

void ClipTokenizer::init(std::vector<std::pair<std::string, std::string>> merges,
                         std::unordered_map<std::string, std::int64_t> vocab, const std::string& source) {
  source_ = source;
  vocab_ = std::move(vocab);
  for (std::size_t i = 0; i < merges.size(); ++i)
    merge_rank_.emplace(merges[i].first + " " + merges[i].second, static_cast<int>(i));
  auto id_of = [&](const std::string& token) {
    const auto it = vocab_.find(token);
    if (it == vocab_.end()) fail_file(source, "vocabulary lacks '" + token + "'");
    return it->second;
  };
  start_id_ = id_of(kStartToken);
  end_id_ = id_of(kEndToken);
  bang_id_ = id_of("!");
  for (const auto& symbol : byte_symbols()) {
    id_of(symbol);
    id_of(symbol + "</w>");
  }
}

ClipTokenizer ClipTokenizer::from_openai_gz(const std::string& gz_path) {
  const auto merges = parse_merges(split_lines(read_gz(gz_path)), gz_path);
  // The vocabulary SimpleTokenizer derives: bytes, bytes + "</w>", one per merge, specials.
  std::vector<std::string> list;
  for (const auto& [b, c] : bytes_to_unicode()) list.push_back(code_point_utf8(c));
  for (std::size_t i = 0; i < 256; ++i) list.push_back(list[i] + "</w>");
  for (const auto& m : merges) list.push_back(m.first + m.second);
  list.push_back(kStartToken);
  list.push_back(kEndToken);
  std::unordered_map<std::string, std::int64_t> vocab;
  for (std::size_t i = 0; i < list.size(); ++i) vocab.emplace(list[i], static_cast<std::int64_t>(i));
  ClipTokenizer t;
  t.init(merges, std::move(vocab), gz_path);
  return t;
}

ClipTokenizer ClipTokenizer::from_hf_files(const std::string& vocab_json, const std::string& merges_txt) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file_text(vocab_json));
  } catch (const nlohmann::json::exception& e) {
    fail_file(vocab_json, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail_file(vocab_json, "expected a JSON object {token: id}");
  std::unordered_map<std::string, std::int64_t> vocab;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!it.value().is_number_integer()) fail_file(vocab_json, "id of '" + it.key() + "' is not an integer");
    vocab.emplace(it.key(), it.value().get<std::int64_t>());
  }
  // transformers reads merges.txt as text.strip().split("\n")[1 : 48895].
  std::string text = read_file_text(merges_txt);
  const auto first = text.find_first_not_of(" \t\r\n");
  const auto last = text.find_last_not_of(" \t\r\n");
  text = first == std::string::npos ? std::string() : text.substr(first, last - first + 1);
  const auto merges = parse_merges(split_lines(text), merges_txt);
  ClipTokenizer t;
  t.init(merges, std::move(vocab), vocab_json);
  return t;
}

ClipTokenizer ClipTokenizer::load(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const fs::path dir(path);
    if (fs::exists(dir / "vocab.json") && fs::exists(dir / "merges.txt"))
      return from_hf_files((dir / "vocab.json").string(), (dir / "merges.txt").string());
    if (fs::is_directory(dir / "tokenizer")) return load((dir / "tokenizer").string());
    fail_file(path, "not a tokenizer folder (needs vocab.json and merges.txt, or a tokenizer/ subfolder)");
  }
  require_regular_file(path);
  if (fs::path(path).extension() == ".gz") return from_openai_gz(path);
  fail_file(path, "not a CLIP vocabulary (expected bpe_simple_vocab_16e6.txt.gz or a folder with vocab.json)");
}

std::int64_t ClipTokenizer::pad_id(TokenizerMode mode) const {
  return mode == TokenizerMode::HfSd1 ? end_id_ : bang_id_;
}

void ClipTokenizer::bpe_append(const std::string& pretoken, std::vector<std::int64_t>& out) const {
  std::vector<std::string> word;
  for (unsigned char b : pretoken) word.push_back(byte_symbols()[b]);
  if (word.empty()) return;
  word.back() += "</w>";
  while (word.size() > 1) {
    int best_rank = std::numeric_limits<int>::max();
    std::size_t best = 0;
    for (std::size_t i = 0; i + 1 < word.size(); ++i) {
      const auto it = merge_rank_.find(word[i] + " " + word[i + 1]);
      if (it != merge_rank_.end() && it->second < best_rank) {
        best_rank = it->second;
        best = i;
      }
    }
    if (best_rank == std::numeric_limits<int>::max()) break;
    const std::string first = word[best], second = word[best + 1];
    std::vector<std::string> merged;
    for (std::size_t i = 0; i < word.size();) {  // every non-overlapping occurrence, left to right
      if (i + 1 < word.size() && word[i] == first && word[i + 1] == second) {
        merged.push_back(first + second);
        i += 2;
      } else {
        merged.push_back(word[i++]);
      }
    }
    word = std::move(merged);
  }
  for (const auto& symbol : word) {
    const auto it = vocab_.find(symbol);
    if (it == vocab_.end()) fail_file(source_, "BPE produced '" + symbol + "', which is not in the vocabulary");
    out.push_back(it->second);
  }
}

void ClipTokenizer::encode_clean(const std::string& cleaned, std::vector<std::int64_t>& out) const {
  for (const auto& piece : pretokenize(to_u32(cleaned))) {
    if (piece == U"<|startoftext|>") out.push_back(start_id_);
    else if (piece == U"<|endoftext|>") out.push_back(end_id_);
    else bpe_append(to_utf8(piece), out);
  }
}

std::int64_t ClipTokenizer::add_token(const std::string& token) {
  if (token.empty()) fail("tokenizer: an added token cannot be empty");
  for (unsigned char c : token)
    if (std::isspace(c)) fail("tokenizer: added token '" + token + "' contains whitespace");
  std::string lower = token;
  for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [t, id] : added_)
    if (t == lower) return id;
  if (vocab_.count(lower) || vocab_.count(lower + "</w>"))
    fail("tokenizer: '" + token + "' is already in the vocabulary; a learned token needs a new string");
  const auto id = static_cast<std::int64_t>(vocab_size());
  added_.emplace_back(lower, id);
  return id;
}

namespace {
// ASCII-case-insensitive "text[i..] starts with token" (tokens are stored lower-cased).
bool starts_with_token(const std::string& text, std::size_t i, const std::string& token, bool ignore_case) {
  if (text.size() - i < token.size()) return false;
  if (!ignore_case) return text.compare(i, token.size(), token) == 0;
  for (std::size_t k = 0; k < token.size(); ++k)
    if (std::tolower(static_cast<unsigned char>(text[i + k])) != static_cast<unsigned char>(token[k])) return false;
  return true;
}
}  // namespace

std::vector<std::int64_t> ClipTokenizer::encode(const std::string& text, TokenizerMode mode) const {
  std::vector<std::int64_t> ids;
  const bool openai = mode == TokenizerMode::OpenAI;
  if (openai && added_.empty()) {
    encode_clean(clip_clean_text(text, true), ids);
    return ids;
  }
  // transformers splits the raw text at its added tokens first (the two specials, and the pad
  // token "!" for SD2, then the user's added tokens) and cleans and tokenises each remaining
  // piece on its own. OpenAI's tokenizer has no added tokens; ours are split out the same way.
  struct Added {
    std::string text;
    std::int64_t id;
    bool ignore_case;
  };
  std::vector<Added> added;
  if (!openai) {
    added = {{kStartToken, start_id_, false}, {kEndToken, end_id_, false}};
    if (mode == TokenizerMode::HfSd2) added.push_back({"!", bang_id_, false});
  }
  for (const auto& [t, id] : added_) added.push_back({t, id, true});
  std::size_t piece_start = 0;
  for (std::size_t i = 0; i < text.size();) {
    const Added* hit = nullptr;
    for (const auto& a : added)
      if (starts_with_token(text, i, a.text, a.ignore_case) && (!hit || a.text.size() > hit->text.size())) hit = &a;
    if (!hit) {
      ++i;
      continue;
    }
    if (i > piece_start) encode_clean(clip_clean_text(text.substr(piece_start, i - piece_start), openai), ids);
    ids.push_back(hit->id);
    i += hit->text.size();
    piece_start = i;
  }
  if (piece_start < text.size()) encode_clean(clip_clean_text(text.substr(piece_start), openai), ids);
  return ids;
}

std::vector<std::int64_t> ClipTokenizer::tokenize_padded(const std::string& text, TokenizerMode mode,
                                                         int max_length) const {
  if (max_length < 2) fail("tokenizer: max_length must be at least 2");
  const auto ids = encode(text, mode);
  std::vector<std::int64_t> out;
  out.reserve(static_cast<std::size_t>(max_length));
  out.push_back(start_id_);
  const std::size_t keep = std::min(ids.size(), static_cast<std::size_t>(max_length - 2));
  out.insert(out.end(), ids.begin(), ids.begin() + static_cast<std::ptrdiff_t>(keep));
  out.push_back(end_id_);
  out.resize(static_cast<std::size_t>(max_length), pad_id(mode));
  return out;
}

}  // namespace texture::models
