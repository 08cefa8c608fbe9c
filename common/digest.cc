#include "common/digest.h"

#include <openssl/evp.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>

#include "common/text.h"

namespace wiser::common {
namespace {

// One SHA-256 computation; throws std::logic_error if libcrypto refuses
// (which would be a broken installation, not bad input).
class Sha256 {
 public:
  Sha256() : context_(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    if (!context_ || EVP_DigestInit_ex(context_.get(), EVP_sha256(), nullptr) != 1) {
      throw std::logic_error("sha256: libcrypto cannot initialise SHA-256");
    }
  }
  void Add(const char* data, size_t size) {
    if (EVP_DigestUpdate(context_.get(), data, size) != 1) {
      throw std::logic_error("sha256: libcrypto update failed");
    }
  }
  std::string Finish() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    if (EVP_DigestFinal_ex(context_.get(), digest, &size) != 1) {
      throw std::logic_error("sha256: libcrypto final failed");
    }
    return "sha256:" + HexBytes(std::string(reinterpret_cast<const char*>(digest), size));
  }

 private:
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> context_;
};

}  // namespace

std::string Sha256Digest(const std::string& bytes) {
  Sha256 sha;
  sha.Add(bytes.data(), bytes.size());
  return sha.Finish();
}

std::string FileSha256Digest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  Sha256 sha;
  char block[1 << 16];
  while (in.read(block, sizeof block) || in.gcount() > 0) {
    sha.Add(block, static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw std::runtime_error("cannot read '" + path + "': read failed");
  return sha.Finish();
}

}  // namespace wiser::common
