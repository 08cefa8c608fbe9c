#include "runs/run_folder.h"

#include <filesystem>
#include <map>
#include <stdexcept>

#include "common/file_io.h"
#include "runs/json_fields.h"

namespace wiser::runs {
namespace fs = std::filesystem;

namespace {

std::string Prefix(const std::string& dir) { return "run '" + dir + "'"; }

struct Line {
  int number = 0;
  EpisodeRecord record;
};

// Parses episodes.jsonl into `run`: records, earlier attempts, problems and
// the valid length. Throws for corruption (a complete line that is not JSON,
// an invalid record).
void ParseEpisodes(const std::string& text, RunFolder* run) {
  std::vector<Line> lines;
  std::string torn;  // reported after the duplicates, in line order
  size_t pos = 0;
  int number = 0;
  while (pos < text.size()) {
    const size_t end = text.find('\n', pos);
    ++number;
    const std::string where = Prefix(run->dir) + ": episodes.jsonl line " + std::to_string(number);
    if (end == std::string::npos) {
      torn = "episodes.jsonl line " + std::to_string(number) + " is torn (no newline); dropped";
      break;
    }
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(text.begin() + pos, text.begin() + end);
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(where + " is not JSON (" + e.what() +
                               "); the file is damaged: move the line aside to read the rest");
    }
    lines.push_back({number, EpisodeRecord::FromJson(json, where)});
    pos = end + 1;
    run->valid_bytes = pos;
  }
  // The final record of each episode: the highest attempt; of equal ones the
  // first.
  std::map<std::string, size_t> final_line;
  std::vector<bool> duplicate(lines.size(), false);
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string key = lines[i].record.Key();
    const auto it = final_line.find(key);
    if (it == final_line.end()) {
      final_line.emplace(key, i);
      continue;
    }
    const EpisodeRecord& kept = lines[it->second].record;
    if (lines[i].record.attempt == kept.attempt) {
      duplicate[i] = true;
      run->problems.push_back(
          "episodes.jsonl line " + std::to_string(lines[i].number) + " repeats episode " + key +
          (kept.attempt > 1 ? " attempt " + std::to_string(kept.attempt) : std::string()) +
          "; the first record is kept");
    } else if (lines[i].record.attempt > kept.attempt) {
      it->second = i;
    }
  }
  if (!torn.empty()) run->problems.push_back(torn);
  std::vector<bool> is_final(lines.size(), false);
  for (const auto& [key, i] : final_line) is_final[i] = true;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (duplicate[i]) continue;
    (is_final[i] ? run->records : run->earlier_attempts).push_back(std::move(lines[i].record));
  }
}

}  // namespace

std::string HeaderPath(const std::string& dir) { return (fs::path(dir) / "run.json").string(); }
std::string EpisodesPath(const std::string& dir) {
  return (fs::path(dir) / "episodes.jsonl").string();
}
std::string ReplayPath(const std::string& dir) { return (fs::path(dir) / "replay.json").string(); }
std::string VideosDir(const std::string& dir) { return (fs::path(dir) / "videos").string(); }
std::string FramesDir(const std::string& dir) { return (fs::path(dir) / "frames").string(); }
std::string ConnectionsPath(const std::string& dir) {
  return (fs::path(dir) / "connections.jsonl").string();
}

int RunFolder::errors() const {
  int n = 0;
  for (const EpisodeRecord& r : records) n += r.outcome == Outcome::kError;
  return n;
}

const EpisodeRecord* RunFolder::Find(const std::string& key) const {
  for (const EpisodeRecord& r : records) {
    if (r.Key() == key) return &r;
  }
  return nullptr;
}

RunFolder ReadRunFolder(const std::string& dir) {
  RunFolder run;
  run.dir = dir;
  const fs::path path(dir);
  run.name = (path.has_filename() ? path : path.parent_path()).filename().string();
  if (!fs::is_directory(path)) throw std::runtime_error(Prefix(dir) + ": no such folder");
  const std::string header_path = HeaderPath(dir);
  if (!fs::is_regular_file(header_path)) {
    throw std::runtime_error(Prefix(dir) +
                             ": no run.json (not a run folder; `wiser eval --run-dir` writes one)");
  }
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(common::ReadFile(header_path));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(Prefix(dir) + ": run.json is not valid JSON: " + e.what());
  }
  run.header = RunHeader::FromJson(header, Prefix(dir));
  const std::string episodes = EpisodesPath(dir);
  if (fs::exists(episodes)) ParseEpisodes(common::ReadFile(episodes), &run);

  const std::string replay = ReplayPath(dir);
  if (fs::is_regular_file(replay)) {
    try {
      nlohmann::json verdict = nlohmann::json::parse(common::ReadFile(replay));
      if (verdict.is_object()) {
        run.replay = std::move(verdict);
      } else {
        run.replay_problem = "replay.json is not a JSON object; treated as not replayed";
      }
    } catch (const nlohmann::json::exception&) {
      run.replay_problem = "replay.json is not valid JSON; treated as not replayed";
    }
  }
  return run;
}

void WriteRunFolder(const std::string& dir, const RunHeader& header,
                    const std::vector<EpisodeRecord>& records) {
  if (fs::exists(HeaderPath(dir))) {
    throw std::runtime_error(Prefix(dir) + ": already holds a run; give a new folder");
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(Prefix(dir) + ": cannot create the folder: " + ec.message());
  std::string lines;
  for (const EpisodeRecord& r : records) lines += CanonicalJson(r.ToJson()) + "\n";
  common::WriteFileAtomically(EpisodesPath(dir), lines);
  common::WriteFileAtomically(HeaderPath(dir), PrettyJson(header.ToJson()));
}

RunWriter::RunWriter(const std::string& dir, RunHeader header)
    : dir_(dir), header_(std::move(header)) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw std::runtime_error("run folder '" + dir +
                             "' cannot be created: " + (ec ? ec.message() : "not a folder"));
  }
  existing_.dir = dir;
  if (fs::exists(HeaderPath(dir))) {
    existing_ = ReadRunFolder(dir);
    resumed_ = true;
    const auto diffs =
        JsonDifferences(existing_.header.config.ToJson(), header_.config.ToJson(), "config");
    if (!diffs.empty()) {
      std::string text;
      for (const auto& d : diffs) text += "\n  " + d;
      throw std::runtime_error("run folder '" + dir +
                               "' holds a run with a different config (the folder vs this "
                               "command):" +
                               text + "\nuse another --run-dir, or the same flags to resume");
    }
    // Cut a torn tail so the next append starts on a fresh line.
    const std::string path = EpisodesPath(dir);
    if (fs::exists(path) && fs::file_size(path) != existing_.valid_bytes) {
      common::WriteFileAtomically(path, common::ReadFile(path).substr(0, existing_.valid_bytes));
    }
    // Keep the first session's context and the pinned identity.
    const int planned = header_.context.planned_episodes;
    header_.context = existing_.header.context;
    if (planned >= 0) header_.context.planned_episodes = planned;
    header_.identity = existing_.header.identity;
    header_.identity_changes = existing_.header.identity_changes;
    header_.extra = existing_.header.extra;
    if (existing_.header.schema_version < kRunSchemaVersion) {
      header_.context.upgraded_from_schema_version = existing_.header.schema_version;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  WriteHeaderLocked();
}

RunHeader RunWriter::header() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return header_;
}

void RunWriter::UpdateHeader(const std::function<void(RunHeader&)>& change) {
  std::lock_guard<std::mutex> lock(mutex_);
  change(header_);
  WriteHeaderLocked();
}

void RunWriter::WriteHeaderLocked() {
  header_.schema_version = kRunSchemaVersion;
  common::WriteFileAtomically(HeaderPath(dir_), PrettyJson(header_.ToJson()));
}

void RunWriter::Append(const EpisodeRecord& record) {
  const std::string line = CanonicalJson(record.ToJson()) + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  common::AppendDurably(EpisodesPath(dir_), line);
}

}  // namespace wiser::runs
