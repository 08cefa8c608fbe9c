// Run folders as the reports read them: the run-folder library's reader
// (runs/run_folder.h), plus the header's config and context as JSON for the
// tables that copy them. This library reads result files only and links no
// simulator.
//
// A RunData is a plain value: loading is the only I/O. Thread-compatible.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "runs/counts.h"
#include "runs/episode_record.h"
#include "runs/rates.h"
#include "runs/run_folder.h"

namespace wiser::reports {

// The run-folder types, as the reports name them.
using runs::Counts;
using runs::EpisodeRecord;
using runs::Interval;
using runs::kSplits;
using runs::MakeRate;
using runs::Outcome;
using runs::OutcomeName;
using runs::Rate;
using runs::RoundTo;
using runs::WilsonInterval;

struct RunData {
  std::string dir;                       // as given
  std::string name;                      // the folder's last component
  runs::RunHeader header;                // run.json
  nlohmann::json config_json;            // header.config as JSON
  nlohmann::json context_json;           // header.context as JSON
  std::vector<EpisodeRecord> records;    // the latest attempt of each episode, file order
  int earlier_attempts = 0;              // superseded attempts kept in episodes.jsonl
  std::vector<std::string> problems;     // torn or repeated lines, unreadable replay.json
  std::optional<nlohmann::json> replay;  // replay.json, if present and valid JSON
  int planned_episodes = -1;             // context.planned_episodes; -1 if absent

  const nlohmann::json& config() const { return config_json; }
  const nlohmann::json& context() const { return context_json; }
};

// Reads a run folder (runs::ReadRunFolder); throws std::runtime_error with
// its message for what cannot be read.
RunData LoadRun(const std::string& dir);

}  // namespace wiser::reports
