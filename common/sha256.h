#pragma once
// SHA-256 of files, for the traceability of a signed report (OpenSSL's
// libcrypto does the hashing).

#include <filesystem>
#include <string>

namespace ejectid {

// Lower-case hex SHA-256 of `bytes`.
std::string Sha256Hex(const std::string& bytes);

// Of a file's contents; of a folder (a film as frames), the SHA-256 of the
// lines "<name> <sha256>\n" of its regular files in name order. Throws
// InputError naming the path when it cannot be read.
std::string Sha256OfPath(const std::filesystem::path& path);

}  // namespace ejectid
