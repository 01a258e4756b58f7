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

}  // namespace ejectid
