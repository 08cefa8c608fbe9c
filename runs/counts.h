// Counts: the one way Grasp / Reach / Success are counted, by every table
// wiser prints or writes (the end-of-run table of eval, serve, merge and
// sweep, the expert's table, and every report and page).
//
// Counting rules (docs/reports.md): every episode record counts once (rounds
// > 1 count every round); an episode with outcome error counts as a failure
// in every rate (its grasp, reach and success count as not achieved, whatever
// its last metrics said) and is also counted under `errors`. Plain values;
// thread-compatible.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "runs/episode_record.h"
#include "runs/rates.h"

namespace wiser::runs {

struct Counts {
  int n = 0;
  int grasp = 0;
  int reach = 0;
  int success = 0;
  int success_once = 0;  // success at any step (records with diagnostics)
  int errors = 0;

  void Add(const EpisodeRecord& record);
  // The same for an episode that is not a record (the expert's table).
  void Add(Outcome outcome, const RecordMetrics& metrics);

  Rate Grasp() const { return MakeRate(grasp, n); }
  Rate Reach() const { return MakeRate(reach, n); }
  Rate Success() const { return MakeRate(success, n); }
  Rate SuccessOnce() const { return MakeRate(success_once, n); }
};

// The splits in table order.
inline constexpr const char* kSplits[] = {"train", "test"};

// split -> counts over `records`.
std::map<std::string, Counts> CountBySplit(const std::vector<EpisodeRecord>& records);

// The per-split table every command prints at its end, Markdown:
//   | split | episodes | grasp | reach | success | errors |
// with each rate as "0.500 (1/2)"; `extra_title` / `extra` add a column per
// split (e.g. env steps/s), `with_success_once` the expert's success-once
// column. Splits without episodes are left out.
struct SplitTableColumn {
  std::string title;
  std::map<std::string, std::string> by_split;  // split -> cell text
};
std::string SplitTable(const std::map<std::string, Counts>& by_split, bool with_success_once,
                       const std::vector<SplitTableColumn>& extra = {});

// "0.500 (1/2)"; "-" for n == 0.
std::string CountedRate(const Rate& rate);

}  // namespace wiser::runs

namespace wiser::runs {

// The clamped action rows of a run's records (EpisodeRecord::clamped) added
// up: how many episodes had any, how many rows, and per action entry.
struct ClampTotals {
  int episodes = 0;
  int rows = 0;
  std::array<int, kRecordActionSize> entries{};
  // "2 episodes, 37 action rows (joint 1 in 37, gripper in 5)"; "" when no
  // row was clamped. Rows `width` wide (a control mode's, whose entries were
  // clipped) other than 8 name their entries "entry 1" ... and "gripper".
  std::string Text(int width = kRecordActionSize) const;
};
ClampTotals CountClamped(const std::vector<EpisodeRecord>& records);

}  // namespace wiser::runs
