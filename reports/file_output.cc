#include "reports/file_output.h"

#include <filesystem>
#include <stdexcept>

#include "common/file_io.h"

namespace wiser::reports {
namespace fs = std::filesystem;

void WriteTextFile(const std::string& path, const std::string& contents) {
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  if (ec) {
    throw std::runtime_error("cannot create the folder of '" + path + "': " + ec.message());
  }
  common::WriteFileAtomically(path, contents);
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
