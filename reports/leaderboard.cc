#include "reports/leaderboard.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "reports/assets.h"

namespace wiser::reports {

namespace {

// a/b > c/d for non-negative counts, exactly; an empty split ranks last.
int CompareFractions(const Counts& a, const Counts& b, int Counts::*field) {
  if (a.n == 0 || b.n == 0) return a.n == b.n ? 0 : (a.n == 0 ? -1 : 1);
  const long long lhs = static_cast<long long>(a.*field) * b.n;
  const long long rhs = static_cast<long long>(b.*field) * a.n;
  return lhs < rhs ? -1 : (lhs > rhs ? 1 : 0);
}

// >0 if a ranks above b, 0 if tied.
int CompareRuns(const RunSummary& a, const RunSummary& b) {
  if (const int c = CompareFractions(a.Split("test"), b.Split("test"), &Counts::success); c != 0) {
    return c;
  }
  return CompareFractions(a.Split("train"), b.Split("train"), &Counts::success);
}

template <typename T>
T Field(const nlohmann::json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw std::runtime_error(where + ": no '" + key + "'");
  }
  try {
    return object[key].get<T>();
  } catch (const nlohmann::json::exception&) {
    throw std::runtime_error(where + ": '" + key + "' has the wrong type: " + object[key].dump());
  }
}

void Metrics(const nlohmann::json& row, const char* key, double* out, const std::string& where) {
  const nlohmann::json& m = Field<nlohmann::json>(row, key, where);
  const std::string w = where + " " + key;
  out[0] = Field<double>(m, "grasp", w);
  out[1] = Field<double>(m, "reach", w);
  out[2] = Field<double>(m, "success", w);
  for (int i = 0; i < 3; ++i) {
    if (out[i] < 0 || out[i] > 1) {
      throw std::runtime_error(w + ": rate " + std::to_string(out[i]) + " is outside [0, 1]");
    }
  }
}

}  // namespace

std::vector<const RunSummary*> Leaderboard::AllReadable() const {
  std::vector<const RunSummary*> all;
  for (const auto& r : ranked) all.push_back(&r.summary);
  for (const auto& r : unranked) all.push_back(&r);
  for (const auto& r : excluded) {
    if (r.readable()) all.push_back(&r);
  }
  return all;
}

Leaderboard BuildLeaderboard(std::vector<RunSummary> runs) {
  // Runs that share a label are told apart by their folder's name.
  std::map<std::string, int> uses;
  for (const auto& run : runs) ++uses[run.label];
  for (auto& run : runs) {
    if (uses[run.label] > 1 && !run.name.empty() && run.name != run.label) {
      run.label += " (" + run.name + ")";
    }
  }
  Leaderboard board;
  std::vector<RunSummary> standard;
  for (auto& run : runs) {
    if (run.standard()) {
      standard.push_back(std::move(run));
    } else if (run.comparable()) {
      board.unranked.push_back(std::move(run));
    } else {
      board.excluded.push_back(std::move(run));
    }
  }
  std::stable_sort(standard.begin(), standard.end(), [](const RunSummary& a, const RunSummary& b) {
    if (const int c = CompareRuns(a, b); c != 0) return c > 0;
    if (a.label != b.label) return a.label < b.label;
    return a.name < b.name;
  });
  for (size_t i = 0; i < standard.size(); ++i) {
    RankedRun r;
    r.rank = static_cast<int>(i) + 1;
    if (i > 0 && CompareRuns(standard[i], board.ranked.back().summary) == 0) {
      r.rank = board.ranked.back().rank;
    }
    r.summary = std::move(standard[i]);
    board.ranked.push_back(std::move(r));
  }
  return board;
}

std::vector<const RankedRun*> RunsBesideReference(const Leaderboard& board,
                                                  const PaperReference& reference) {
  std::vector<const RankedRun*> beside;
  for (const RankedRun& r : board.ranked) {
    const RunSummary& run = r.summary;
    if (run.provenance.compares_with.empty()) continue;
    if (run.verification != Verification::kVerified && run.verification != Verification::kLive) {
      continue;
    }
    const bool known = std::any_of(
        reference.rows.begin(), reference.rows.end(),
        [&](const ReferenceRow& row) { return row.group == run.provenance.compares_with; });
    if (known) beside.push_back(&r);
  }
  return beside;
}

PaperReference ParsePaperReference(const nlohmann::json& json, const std::string& source) {
  PaperReference ref;
  const nlohmann::json& src = Field<nlohmann::json>(json, "source", source);
  const std::string where = source + " source";
  ref.title = Field<std::string>(src, "title", where);
  ref.authors = Field<std::string>(src, "authors", where);
  ref.table = Field<std::string>(src, "table", where);
  ref.code = Field<std::string>(src, "code", where);
  ref.simulator = Field<std::string>(src, "simulator", where);
  ref.note = Field<std::string>(src, "note", where);
  const auto rows = Field<std::vector<nlohmann::json>>(json, "rows", source);
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string w = source + " rows[" + std::to_string(i) + "]";
    ReferenceRow row;
    row.method = Field<std::string>(rows[i], "method", w);
    row.group = Field<std::string>(rows[i], "group", w);
    row.average = rows[i].value("average", false);
    if (rows[i].contains("gpu_hours") && !rows[i]["gpu_hours"].is_null()) {
      row.gpu_hours = Field<double>(rows[i], "gpu_hours", w);
    }
    Metrics(rows[i], "train", row.train, w);
    Metrics(rows[i], "test", row.test, w);
    ref.rows.push_back(std::move(row));
  }
  if (ref.rows.empty()) throw std::runtime_error(source + ": no rows");
  return ref;
}

const PaperReference& BundledPaperReference() {
  static const PaperReference ref = [] {
    const std::string_view text = EmbeddedAsset("paper_reference.json");
    return ParsePaperReference(nlohmann::json::parse(text.begin(), text.end()),
                               "reports/paper_reference.json");
  }();
  return ref;
}

}  // namespace wiser::reports
