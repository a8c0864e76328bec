// Tokens and numbers of the text mesh formats (OBJ, MTL, OFF) for the one-pass readers: the
// pre-checks' rules (io/mesh_validate.cpp) without allocating per line.
#pragma once

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace texture::text_tokens {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// Lines of a text held in memory, numbered from 1 for messages.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const char* begin = text_.data() + pos_;
    const void* nl = std::memchr(begin, '\n', text_.size() - pos_);
    const size_t length = nl ? static_cast<size_t>(static_cast<const char*>(nl) - begin) : text_.size() - pos_;
    line = std::string_view(begin, length);
    pos_ += length + 1;
    ++number_;
    return true;
  }
  size_t number() const { return number_; }
  size_t remaining() const { return pos_ >= text_.size() ? 0 : text_.size() - pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0, number_ = 0;
};

inline std::string at_line(size_t line) { return "line " + std::to_string(line) + ": "; }

// Whitespace-separated tokens of one line into a reused vector (no allocation per line).
inline void split_into(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  const char* p = line.data();
  const char* end = p + line.size();
  while (p < end) {
    while (p < end && is_space(*p)) ++p;
    const char* start = p;
    while (p < end && !is_space(*p)) ++p;
    if (p > start) tokens.emplace_back(start, static_cast<size_t>(p - start));
  }
}

// The pre-check's number rules (strtod: a leading '+', hex, "inf"), with from_chars taking the
// plain decimals that make up nearly every file.
enum class Number { ok, not_a_number, not_finite };
inline Number parse_float(std::string_view token, float& value) {
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc() && end == token.data() + token.size())
    return std::isfinite(value) ? Number::ok : Number::not_finite;
  char buffer[80];
  if (token.empty() || token.size() >= sizeof(buffer)) return Number::not_a_number;
  std::memcpy(buffer, token.data(), token.size());
  buffer[token.size()] = '\0';
  char* stop = nullptr;
  const double d = std::strtod(buffer, &stop);
  if (stop != buffer + token.size()) return Number::not_a_number;
  if (!std::isfinite(d)) return Number::not_finite;
  value = static_cast<float>(d);  // may overflow to inf: refused later, as by the assimp path
  return Number::ok;
}

inline bool parse_index(std::string_view token, long long& value) {
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc() && end == token.data() + token.size()) return true;
  char buffer[32];
  if (token.empty() || token.size() >= sizeof(buffer)) return false;
  std::memcpy(buffer, token.data(), token.size());
  buffer[token.size()] = '\0';
  char* stop = nullptr;
  errno = 0;
  value = std::strtoll(buffer, &stop, 10);
  return errno == 0 && stop == buffer + token.size();
}

}  // namespace texture::text_tokens
