// SHA-256 digests (OpenSSL's libcrypto) for identities that must not change
// unnoticed: a policy's metadata and parameters, learned weight files.
// Pure functions; safe from any thread.
#pragma once

#include <string>

namespace wiser::common {

// "sha256:" followed by the 64 hex digits of SHA-256(bytes).
std::string Sha256Digest(const std::string& bytes);

// The same of a file's contents, read in blocks. Throws std::runtime_error
// naming the file if it cannot be read.
std::string FileSha256Digest(const std::string& path);

}  // namespace wiser::common
