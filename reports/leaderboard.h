// The leaderboard: runs sorted into three tables, and the seed paper's own
// numbers kept apart from them.
//
//   ranked    standard-protocol runs (every task of both splits once, default
//             cameras, complete), ranked by test success, ties by train
//             success; equal pairs share a rank
//   unranked  complete, comparable runs that depart from the standard protocol
//             (a subset of tasks, other cameras, ...), listed with how
//   excluded  runs that cannot be compared at all: unreadable folders, other
//             schema versions, incomplete runs, other catalog versions; shown
//             with the reason, never averaged into anything
//
// The paper's Table 1 was measured in the original ManiSkill 3 implementation,
// a different simulator: it is a reference table, never ranked with our runs.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "reports/run_summary.h"

namespace wiser::reports {

struct RankedRun {
  int rank = 0;  // 1-based; tied runs share the smaller rank
  RunSummary summary;
};

struct Leaderboard {
  std::vector<RankedRun> ranked;
  std::vector<RunSummary> unranked;  // in input order
  std::vector<RunSummary> excluded;  // in input order
  // Every readable summary in page order: ranked, unranked, then the readable
  // excluded ones.
  std::vector<const RunSummary*> AllReadable() const;
};

// Sorts `runs` into the three tables; runs that share a label get their
// folder's name after it ("my-policy (run-a)"). Ranking is by the test success rate,
// then the train success rate (both as exact fractions), then label and
// folder name for a stable order among ties.
Leaderboard BuildLeaderboard(std::vector<RunSummary> runs);

// One row of the paper's Table 1.
struct ReferenceRow {
  std::string method;
  std::string group;                // "VLA", "GWM-MPC", "GWM ablation"
  bool average = false;             // the paper's own "Baseline Average" row
  std::optional<double> gpu_hours;  // "H100 GPU Hours"; absent where the paper gives "-"
  double train[3] = {0, 0, 0};      // grasp, reach, success
  double test[3] = {0, 0, 0};
};

struct PaperReference {
  std::string title;
  std::string authors;
  std::string table;  // "Table 1 (tab:eval_results)"
  std::string code;   // URL of the original code
  std::string simulator;
  std::string note;
  std::vector<ReferenceRow> rows;
};

// Parses reports/paper_reference.json's format; `source` names the file in
// error messages. Throws std::runtime_error naming the field.
// The ranked runs, verified by replay or evaluated live, whose policy declares
// one of `reference`'s groups (Provenance::compares_with), in rank order:
// shown beside the paper's rows of that group, never mixed into them.
std::vector<const RankedRun*> RunsBesideReference(const Leaderboard& board,
                                                  const PaperReference& reference);

PaperReference ParsePaperReference(const nlohmann::json& json, const std::string& source);
// The bundled reports/paper_reference.json (compiled in).
const PaperReference& BundledPaperReference();

}  // namespace wiser::reports
