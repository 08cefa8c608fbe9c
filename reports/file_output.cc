#include "reports/file_output.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <thread>

namespace wiser::reports {
namespace fs = std::filesystem;

void WriteTextFile(const std::string& path, const std::string& contents) {
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  if (ec) {
    throw std::runtime_error("cannot create the folder of '" + path + "': " + ec.message());
  }
  // A name private to this process and thread, so concurrent writers of the
  // same file never share a temporary.
  const std::string temp = path + ".tmp." + std::to_string(::getpid()) + "." +
                           std::to_string(std::hash<std::thread::id>()(std::this_thread::get_id()));
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write '" + temp + "': " + std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      fs::remove(temp, ec);
      throw std::runtime_error("cannot write '" + temp + "': " + std::strerror(errno));
    }
  }
  fs::rename(temp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw std::runtime_error("cannot move '" + temp + "' to '" + path + "': " + ec.message());
  }
}

void WriteFiles(const std::string& dir, const std::map<std::string, std::string>& files) {
  for (const auto& [name, contents] : files)
    WriteTextFile((fs::path(dir) / name).string(), contents);
}

void CopyMedia(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::create_directories(fs::path(to).parent_path(), ec);
  if (ec) throw std::runtime_error("cannot create the folder of '" + to + "': " + ec.message());
  if (fs::exists(to) && fs::equivalent(from, to, ec)) return;
  fs::remove(to, ec);
  fs::create_hard_link(from, to, ec);
  if (!ec) return;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) {
    throw std::runtime_error("cannot copy '" + from + "' to '" + to + "': " + ec.message());
  }
}

}  // namespace wiser::reports
