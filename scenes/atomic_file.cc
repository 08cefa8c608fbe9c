#include "scenes/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <thread>

namespace wiser::scenes {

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
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("short write to '" + tmp + "': " + why);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot flush '" + tmp + "': " + why);
  }
  CommitTemporaryFile(tmp, path);
}

}  // namespace wiser::scenes
