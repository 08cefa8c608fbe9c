#include "datasets/exporter.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "datasets/lerobot_v21.h"
#include "datasets/lerobot_v30.h"
#include "datasets/rlds.h"

namespace wiser::datasets {

const std::vector<std::string>& ExportFormats() {
  static const std::vector<std::string> kFormats = {"lerobot-v2.1", "lerobot-v3", "rlds"};
  return kFormats;
}

std::unique_ptr<DatasetExporter> MakeExporter(const std::string& format,
                                              const ExportOptions& options) {
  if (format == "lerobot-v2.1") return MakeLeRobotV21Exporter(options);
  if (format == "lerobot-v3" || format == "lerobot-v3.0") return MakeLeRobotV30Exporter(options);
  if (format == "rlds") return MakeRldsExporter(options);
  std::string valid;
  for (const std::string& f : ExportFormats()) valid += (valid.empty() ? "" : ", ") + f;
  throw std::invalid_argument("unknown format '" + format + "'; valid: " + valid);
}

void WriteFileReplacing(const std::string& path, const std::string& bytes) {
  const std::string temporary = path + "." + std::to_string(::getpid()) + ".part";
  std::FILE* f = std::fopen(temporary.c_str(), "wb");
  if (f == nullptr) {
    throw std::runtime_error("export: cannot create " + temporary + ": " + std::strerror(errno));
  }
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool closed = std::fclose(f) == 0;
  std::error_code error;
  if (written && closed) std::filesystem::rename(temporary, path, error);
  if (!written || !closed || error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error("export: cannot write " + path);
  }
}

}  // namespace wiser::datasets
