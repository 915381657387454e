// text_parse.hpp: locale-independent number parsing and whitespace tokenising for the text formats
// (obj, ply ascii, bvh). Numbers must fill the whole token: "3.1+e2" or "12abc" are rejected.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace skirt::io {

// Accepts an optional leading '+', which std::from_chars does not.
template <class T>
inline bool parse_number(std::string_view tok, T& out) {
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits a line at runs of blanks (spaces, tabs, CR); no empty tokens.
inline void split_blanks(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

// Iterates lines ending in `eol` ('\n' by default, which also reads CRLF: split_blanks drops the CR;
// '\r' for files with lone CR line ends) with 1-based numbers (a final line without `eol` counts).
class LineReader {
 public:
  explicit LineReader(std::string_view text, char eol = '\n') : text_(text), eol_(eol) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t end = text_.find(eol_, pos_);
    const size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    pos_ = stop + 1;
    ++number_;
    return true;
  }
  int number() const { return number_; }
  size_t offset() const { return pos_; }  // byte offset of the next line

 private:
  std::string_view text_;
  char eol_;
  size_t pos_ = 0;
  int number_ = 0;
};

}  // namespace skirt::io
