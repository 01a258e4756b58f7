#pragma once
// Checks on text files that every parser shares.

#include <optional>
#include <string>
#include <utility>

namespace ejectid {

// The 1-based line and column of the first byte that is not part of valid
// UTF-8 (overlong forms, surrogates and code points past U+10FFFF
// included), or of a NUL byte, which no text file holds; nullopt if none.
std::optional<std::pair<int, int>> FindBadByte(const std::string& text);

// `input` without a leading UTF-8 byte-order mark (spreadsheet exports add
// one); throws InputError("<name>:<line>", "column <c>: not UTF-8 text
// (invalid byte)") at FindBadByte's first bad byte.
std::string CheckedText(const std::string& input, const std::string& name);

// Throws InputError(where, "column <c>: control character 0x<NN>") at the
// first byte below 0x20 other than a tab, or 0x7F, in one line of text.
void RejectControlBytes(const std::string& line, const std::string& where);

// Nothing the tool reads (metres, degrees, pixels, seconds, frames) comes
// near this; a larger value is a unit mix-up or garbage.
inline constexpr double kMaxInputMagnitude = 1e9;

// A whole field read as a double (a leading '+' allowed), finite and with
// |value| <= kMaxInputMagnitude; otherwise throws InputError(where,
// "<column>: ...") saying which of these it is not.
double ParseFiniteNumber(const std::string& field, const std::string& column, const std::string& where);

}  // namespace ejectid
