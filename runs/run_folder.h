// Run folders: what every evaluation writes and what resume, merge, replay
// and the reports read, through this one reader and writer.
//
//   RUN/run.json        the run header (run_header.h), written atomically
//   RUN/episodes.jsonl  one episode record (episode_record.h) per line,
//                       appended with a single write and fsync: a crash loses
//                       at most the episode in flight. A torn last line is
//                       dropped when read (and cut off when the run is
//                       opened for resuming).
//   RUN/replay.json     the verdict of `wiser replay`
//   RUN/videos/, RUN/frames/   optional media, named by EpisodeStem
//   RUN/connections.jsonl  `wiser serve`: every connection that dialed in
//                       and its fate (policies/dial_in_server.h)
//
// An episode may have several records: a resume runs an episode that ended in
// error again and appends the new attempt. The highest attempt is the
// episode's result; earlier attempts stay in the file and are listed apart.
// Two records of the same attempt are a duplicate: the first is kept.
#pragma once

#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "runs/episode_record.h"
#include "runs/run_header.h"

namespace wiser::runs {

std::string HeaderPath(const std::string& dir);       // RUN/run.json
std::string EpisodesPath(const std::string& dir);     // RUN/episodes.jsonl
std::string ReplayPath(const std::string& dir);       // RUN/replay.json
std::string VideosDir(const std::string& dir);        // RUN/videos
std::string FramesDir(const std::string& dir);        // RUN/frames
std::string ConnectionsPath(const std::string& dir);  // RUN/connections.jsonl

struct RunFolder {
  std::string dir;   // as given
  std::string name;  // the folder's last component
  RunHeader header;
  std::vector<EpisodeRecord> records;           // the latest attempt of each episode, file order
  std::vector<EpisodeRecord> earlier_attempts;  // superseded attempts, file order
  std::vector<std::string> problems;            // of episodes.jsonl: torn last line, duplicates
  std::optional<nlohmann::json> replay;         // replay.json, if present and a JSON object
  std::string replay_problem;                   // why replay.json is ignored; "" if it is not
  std::size_t valid_bytes = 0;                  // length of episodes.jsonl without a torn tail

  // Final records whose outcome is error.
  int errors() const;
  // The final record of `key` ("test/animal/4#0"), or null.
  const EpisodeRecord* Find(const std::string& key) const;
};

// Reads a run folder. Throws std::runtime_error with a message that starts
// "run 'DIR': " and names what is wrong: no such folder, no run.json, run.json
// not JSON or of a schema version this build does not read, a complete line
// of episodes.jsonl that is not JSON, or a record that is not a valid episode
// record (naming the line and the field). A torn last line and a duplicate are
// recorded in `problems`, an unreadable replay.json in `replay_problem`.
RunFolder ReadRunFolder(const std::string& dir);

// Writes a complete run folder at once (wiser merge): the records (in the
// order given), then run.json. `dir` must not hold a run. Throws
// std::runtime_error on I/O failure.
void WriteRunFolder(const std::string& dir, const RunHeader& header,
                    const std::vector<EpisodeRecord>& records);

// The writer of a run in progress. Thread-safe: Append and UpdateHeader may be
// called from several workers (a mutex guards the files and the header).
class RunWriter {
 public:
  // Creates `dir` with `header`, or opens the run it holds for resuming:
  // then `header.config` must equal the stored config (throws
  // std::runtime_error listing what differs), a torn tail is cut, the stored
  // context (the first session's), identity and identity changes are kept,
  // and existing() holds what the folder held. An older schema's run.json is
  // rewritten in the current schema (context.upgraded_from_schema_version).
  RunWriter(const std::string& dir, RunHeader header);

  const std::string& dir() const { return dir_; }
  // The folder as it was opened (empty records for a new run).
  const RunFolder& existing() const { return existing_; }
  bool resumed() const { return resumed_; }

  // A copy of the current header.
  RunHeader header() const;
  // Applies `change` to the header and rewrites run.json atomically, under the
  // writer's lock.
  void UpdateHeader(const std::function<void(RunHeader&)>& change);
  // Appends one record (one line, fsync). Throws std::runtime_error on I/O
  // failure.
  void Append(const EpisodeRecord& record);

 private:
  void WriteHeaderLocked();

  std::string dir_;
  RunFolder existing_;
  bool resumed_ = false;
  RunHeader header_;
  mutable std::mutex mutex_;  // guards header_, run.json and appends to episodes.jsonl
};

}  // namespace wiser::runs
