#include "benchmark/run_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "scenes/atomic_file.h"

namespace wiser::benchmark {
namespace fs = std::filesystem;

namespace {

std::string EpisodesPath(const std::string& dir) {
  return (fs::path(dir) / "episodes.jsonl").string();
}
std::string HeaderPath(const std::string& dir) { return (fs::path(dir) / "run.json").string(); }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Parses episodes.jsonl; returns the byte length of the complete, valid
// prefix (lines that end in '\n' and parse).
size_t ParseRecords(const std::string& text, std::vector<nlohmann::json>* records,
                    std::vector<std::string>* problems) {
  size_t pos = 0, line_no = 0;
  std::set<std::string> seen;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    ++line_no;
    if (end == std::string::npos) {
      problems->push_back("line " + std::to_string(line_no) + " is torn (no newline; " +
                          std::to_string(text.size() - pos) + " bytes dropped)");
      return pos;
    }
    nlohmann::json record;
    try {
      record = nlohmann::json::parse(text.begin() + pos, text.begin() + end);
    } catch (const nlohmann::json::exception& e) {
      problems->push_back("line " + std::to_string(line_no) + " is not JSON (" + e.what() +
                          "); it and what follows are dropped");
      return pos;
    }
    if (!record.is_object() || !record.contains("task_id") || !record.contains("episode")) {
      problems->push_back("line " + std::to_string(line_no) +
                          " is not an episode record (no task_id/episode); dropped");
      return pos;
    }
    const std::string key =
        EpisodeKey(record["task_id"].get<std::string>(), record["episode"].get<int>());
    if (seen.insert(key).second) {
      records->push_back(std::move(record));
    } else {
      problems->push_back("line " + std::to_string(line_no) + " repeats episode " + key +
                          "; the first record is kept");
    }
    pos = end + 1;
  }
  return pos;
}

}  // namespace

std::string CanonicalJson(const nlohmann::json& value) {
  return value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string EpisodeKey(const std::string& task_id, int episode) {
  return task_id + "#" + std::to_string(episode);
}

RunContents ReadRun(const std::string& dir) {
  RunContents run;
  run.dir = dir;
  const std::string header_path = HeaderPath(dir);
  if (!fs::is_regular_file(header_path)) {
    throw std::runtime_error("run '" + dir + "': no run.json (not a run folder, or incomplete)");
  }
  try {
    run.header = nlohmann::json::parse(ReadFile(header_path));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("run '" + dir + "': run.json is not valid JSON: " + e.what());
  }
  const int schema = run.header.value("schema_version", -1);
  if (schema != kRunSchemaVersion) {
    throw std::runtime_error("run '" + dir + "': schema_version " + std::to_string(schema) +
                             " is not supported; this wiser reads version " +
                             std::to_string(kRunSchemaVersion));
  }
  const std::string episodes = EpisodesPath(dir);
  if (fs::exists(episodes)) ParseRecords(ReadFile(episodes), &run.records, &run.problems);
  return run;
}

std::vector<std::string> JsonDifferences(const nlohmann::json& a, const nlohmann::json& b,
                                         const std::string& prefix) {
  std::vector<std::string> out;
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const std::string path = prefix.empty() ? k : prefix + "." + k;
      if (!a.contains(k)) {
        out.push_back(path + ": (absent) vs " + CanonicalJson(b[k]));
      } else if (!b.contains(k)) {
        out.push_back(path + ": " + CanonicalJson(a[k]) + " vs (absent)");
      } else {
        for (auto& d : JsonDifferences(a[k], b[k], path)) out.push_back(std::move(d));
      }
    }
  } else if (a != b) {
    out.push_back((prefix.empty() ? "value" : prefix) + ": " + CanonicalJson(a) + " vs " +
                  CanonicalJson(b));
  }
  return out;
}

RunLog::RunLog(const std::string& dir, const nlohmann::json& header) : dir_(dir), header_(header) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw std::runtime_error("run folder '" + dir +
                             "' cannot be created: " + (ec ? ec.message() : "not a folder"));
  }
  if (fs::exists(HeaderPath(dir))) {
    RunContents existing = ReadRun(dir);
    const auto diffs = JsonDifferences(header["config"], existing.header["config"]);
    if (!diffs.empty()) {
      std::string text;
      for (const auto& d : diffs) text += "\n  config." + d;
      throw std::runtime_error("run folder '" + dir +
                               "' holds a run with a different config (this command vs the "
                               "folder):" +
                               text + "\nuse another --run-dir, or the same flags to resume");
    }
    // Cut a torn tail so the next append starts on a fresh line.
    const std::string path = EpisodesPath(dir);
    if (fs::exists(path)) {
      const std::string text = ReadFile(path);
      std::vector<nlohmann::json> records;
      std::vector<std::string> problems;
      const size_t good = ParseRecords(text, &records, &problems);
      if (good != text.size()) {
        scenes::WriteFileAtomically(path, text.substr(0, good));
      }
      for (const auto& r : records) {
        finished_.insert(EpisodeKey(r["task_id"].get<std::string>(), r["episode"].get<int>()));
      }
    }
    // Keep the first context; later sessions are listed in `resumed`.
    header_["context"] = existing.header.value("context", nlohmann::json::object());
  }
  WriteHeader(header_);
}

void RunLog::WriteHeader(const nlohmann::json& header) {
  std::lock_guard<std::mutex> lock(mutex_);
  header_ = header;
  scenes::WriteFileAtomically(
      HeaderPath(dir_),
      header_.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

void RunLog::Append(const nlohmann::json& record) {
  const std::string line = CanonicalJson(record) + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string path = EpisodesPath(dir_);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw std::runtime_error("cannot append to '" + path + "': " + why);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    throw std::runtime_error("cannot flush '" + path + "': " + std::strerror(errno));
  }
  finished_.insert(EpisodeKey(record["task_id"].get<std::string>(), record["episode"].get<int>()));
}

}  // namespace wiser::benchmark
