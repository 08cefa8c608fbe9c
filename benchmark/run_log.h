// Run folders: what every evaluation writes, and what resume, merge, replay
// and reports read.
//
//   RUN/run.json        {"schema_version", "config", "operational", "context"}
//                       written atomically; `config` is what defines the
//                       results (a resume must match it exactly),
//                       `operational` how they were obtained (jobs, timeouts).
//   RUN/episodes.jsonl  one JSON record per finished episode, appended with
//                       a single write and fsync: a crash loses at most the
//                       episode in flight. A torn last line is dropped (and
//                       cut off) when the run is opened again.
//   RUN/replay.json     the verdict of `wiser replay` (replay.h).
//   RUN/videos/, RUN/frames/   optional media, named split_category_index_epN.
//
// RunLog is thread-safe: Append may be called from several workers (a mutex
// guards the file).
#pragma once

#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wiser::benchmark {

inline constexpr int kRunSchemaVersion = 1;

// Canonical JSON text: sorted keys (nlohmann's default), invalid UTF-8 from
// policies replaced, no spaces.
std::string CanonicalJson(const nlohmann::json& value);

// The key of an episode in a run: "split/category/index#episode".
std::string EpisodeKey(const std::string& task_id, int episode);

struct RunContents {
  std::string dir;
  nlohmann::json header;                // run.json
  std::vector<nlohmann::json> records;  // in file order
  std::vector<std::string> problems;    // torn lines, duplicates (kept: first)
};

// Reads a run folder. Throws std::runtime_error naming the folder if run.json
// is missing or unreadable, or its schema_version is not kRunSchemaVersion.
RunContents ReadRun(const std::string& dir);

// Lists the keys of `a` that differ from `b` ("config.replan_steps: 20 vs 10"),
// recursively; empty if equal.
std::vector<std::string> JsonDifferences(const nlohmann::json& a, const nlohmann::json& b,
                                         const std::string& prefix = "");

class RunLog {
 public:
  // Creates `dir` with run.json, or opens an existing run for resuming:
  // then `header["config"]` must equal the stored config (throws
  // std::runtime_error listing what differs), torn trailing lines are cut,
  // and finished() holds the episodes already recorded.
  RunLog(const std::string& dir, const nlohmann::json& header);

  const std::string& dir() const { return dir_; }
  const std::set<std::string>& finished() const { return finished_; }
  const nlohmann::json& header() const { return header_; }

  // Updates run.json (atomically), e.g. with the resolved context.
  void WriteHeader(const nlohmann::json& header);
  // Appends one record (one line, fsync). Throws std::runtime_error on I/O
  // failure.
  void Append(const nlohmann::json& record);

 private:
  std::string dir_;
  nlohmann::json header_;
  std::set<std::string> finished_;
  std::mutex mutex_;  // guards appends to episodes.jsonl and finished_
};

}  // namespace wiser::benchmark
