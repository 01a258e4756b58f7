#include "common/text.h"

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "common/input_error.h"

namespace ejectid {

std::optional<std::pair<int, int>> FindBadByte(const std::string& text) {
  int line = 1, col = 1;
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    size_t len = 0;
    uint32_t min = 0;
    if (c == 0) return std::make_pair(line, col);
    if (c < 0x80) {
      len = 1;
    } else if ((c & 0xE0) == 0xC0) {
      len = 2, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      len = 3, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      len = 4, min = 0x10000;
    } else {
      return std::make_pair(line, col);
    }
    if (i + len > n) return std::make_pair(line, col);
    uint32_t cp = len == 1 ? c : c & (0x7F >> len);
    for (size_t k = 1; k < len; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return std::make_pair(line, col);
      cp = (cp << 6) | (s[i + k] & 0x3F);
    }
    if (len > 1 && (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)))
      return std::make_pair(line, col);
    if (c == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
    i += len;
  }
  return std::nullopt;
}

std::string CheckedText(const std::string& input, const std::string& name) {
  std::string text = input.rfind("\xEF\xBB\xBF", 0) == 0 ? input.substr(3) : input;
  if (const auto bad = FindBadByte(text))
    throw InputError(name + ":" + std::to_string(bad->first),
                     "column " + std::to_string(bad->second) + ": not UTF-8 text (invalid byte)");
  return text;
}

void RejectControlBytes(const std::string& line, const std::string& where) {
  for (size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      throw InputError(where, "column " + std::to_string(i + 1) + ": control character " + hex);
    }
  }
}

double ParseFiniteNumber(const std::string& field, const std::string& column, const std::string& where) {
  if (field.empty()) throw InputError(where, column + ": empty, expected a number");
  const char* begin = field.data();
  const char* end = field.data() + field.size();
  if (*begin == '+') ++begin;  // from_chars refuses a leading '+'; spreadsheets write one
  double value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range && ptr == end)
    throw InputError(where, column + ": '" + field + "' is out of range");
  if (ec != std::errc() || ptr != end)
    throw InputError(where, column + ": expected a number, got '" + field + "'");
  if (!std::isfinite(value)) throw InputError(where, column + ": '" + field + "' is not a finite number");
  if (std::abs(value) > kMaxInputMagnitude)
    throw InputError(where, column + ": " + field + " is implausibly large (|value| > 1e9)");
  return value;
}

}  // namespace ejectid
