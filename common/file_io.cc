#include "common/file_io.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace wiser::common {
namespace {

// Writes all of `bytes` to `fd`; returns the errno text of a failure, or "".
std::string WriteAll(int fd, const std::string& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return std::strerror(errno);
    done += static_cast<size_t>(n);
  }
  return "";
}

}  // namespace

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string UniqueTemporaryPath(const std::string& path) {
  static std::atomic<unsigned long long> counter{0};
  const size_t thread = std::hash<std::thread::id>{}(std::this_thread::get_id());
  return path + "." + std::to_string(::getpid()) + "-" + std::to_string(thread % 1000000007ULL) +
         "-" + std::to_string(counter.fetch_add(1)) + ".part";
}

void CommitTemporaryFile(const std::string& temporary, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary);
    throw std::runtime_error("cannot move '" + temporary + "' to '" + path + "': " + ec.message());
  }
}

void WriteFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = UniqueTemporaryPath(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot open '" + tmp + "' for writing: " + std::strerror(errno));
  }
  if (const std::string why = WriteAll(fd, bytes); !why.empty()) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error("short write to '" + tmp + "': " + why);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush '" + tmp + "': " + why);
  }
  CommitTemporaryFile(tmp, path);
}

void AppendDurably(const std::string& path, const std::string& bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  if (const std::string why = WriteAll(fd, bytes); !why.empty()) {
    ::close(fd);
    throw std::runtime_error("cannot append to '" + path + "': " + why);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    throw std::runtime_error("cannot flush '" + path + "': " + std::strerror(errno));
  }
}

}  // namespace wiser::common
