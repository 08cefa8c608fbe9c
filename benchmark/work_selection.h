// Work selection of an evaluation run: which episodes of the plan this
// invocation runs, given what the run folder already holds (resume).
//
// An episode without a record runs. An episode whose latest attempt ended in
// error runs again as its next attempt when retry_errors is set (the earlier
// attempts stay in the folder); otherwise it is kept. Every other record is
// kept. Pure functions of their arguments; thread-compatible.
#pragma once

#include <vector>

#include "benchmark/episode_runner.h"
#include "runs/episode_record.h"

namespace wiser::benchmark {

struct WorkSelection {
  std::vector<EpisodeJob> todo;  // plan order; a retried job has attempt = latest + 1
  int kept = 0;                  // planned episodes whose record stays as it is
  int retried = 0;               // planned episodes whose latest attempt, an error, runs again
};

// Selects the work of `plan` (PlanEpisodes) against `held`, the latest record
// of each episode in the folder (runs::RunFolder::records; where two share a
// key, the later one counts).
WorkSelection SelectWork(const std::vector<EpisodeJob>& plan,
                         const std::vector<runs::EpisodeRecord>& held, bool retry_errors);

// How many planned episodes have no record among `records`.
int CountMissing(const std::vector<EpisodeJob>& plan,
                 const std::vector<runs::EpisodeRecord>& records);

}  // namespace wiser::benchmark
