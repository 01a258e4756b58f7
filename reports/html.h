#pragma once
// Small helpers for writing self-contained HTML: text escaping and base64
// for embedded images (data: URIs need no network and no side files).

#include <string>
#include <string_view>

namespace ejectid::reports {

// Escapes &, <, >, " and ' so that any text is safe in an element or an
// attribute value.
std::string HtmlEscape(std::string_view text);

// RFC 4648 base64 with padding.
std::string Base64Encode(std::string_view bytes);

}  // namespace ejectid::reports
