// The tables of evaluation runs on stdout, for the commands that make run
// folders (`wiser eval`, `wiser serve`, `wiser sweep`, `wiser merge`): the
// library returns results, the command line prints them.
#pragma once

#include <string>
#include <vector>

#include "benchmark/evaluation.h"
#include "runs/episode_record.h"

namespace wiser::benchmark {

// Prints the per-split table of a run's final records (runs::SplitTable,
// with env steps/s) under `title` to stdout.
void PrintRunSummary(const std::string& title, const std::vector<runs::EpisodeRecord>& records);

// Prints the summary of the run folder `result` ends with to stdout, under
// "wiser COMMAND  LABEL  (N of M planned episodes in RUN_DIR)", then, if some
// of its episodes ended in error, a note on stderr saying what running the
// same command again does with them.
void PrintEvaluationSummary(const EvaluationConfig& config, const EvaluationResult& result);

}  // namespace wiser::benchmark
