#include "runs/counts.h"

#include <algorithm>
#include <cstdio>

namespace wiser::runs {

void Counts::Add(Outcome outcome, const RecordMetrics& m) {
  ++n;
  if (outcome == Outcome::kError) {
    ++errors;
    return;
  }
  grasp += m.grasp;
  reach += m.reach;
  success += m.success;
  success_once += m.success_once;
}

void Counts::Add(const EpisodeRecord& record) { Add(record.outcome, record.metrics); }

std::map<std::string, Counts> CountBySplit(const std::vector<EpisodeRecord>& records) {
  std::map<std::string, Counts> by_split;
  for (const EpisodeRecord& r : records) by_split[r.split].Add(r);
  return by_split;
}

std::string CountedRate(const Rate& r) {
  if (r.n == 0) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.3f (%d/%d)", RoundTo(r.rate, 3), r.k, r.n);
  return text;
}

std::string SplitTable(const std::map<std::string, Counts>& by_split, bool with_success_once,
                       const std::vector<SplitTableColumn>& extra) {
  std::vector<std::string> titles = {"split", "episodes", "grasp", "reach", "success"};
  if (with_success_once) titles.push_back("success once");
  titles.push_back("errors");
  for (const auto& column : extra) titles.push_back(column.title);
  std::vector<std::vector<std::string>> rows;
  for (const char* split : kSplits) {
    const auto it = by_split.find(split);
    if (it == by_split.end() || it->second.n == 0) continue;
    const Counts& c = it->second;
    std::vector<std::string> row = {split, std::to_string(c.n), CountedRate(c.Grasp()),
                                    CountedRate(c.Reach()), CountedRate(c.Success())};
    if (with_success_once) row.push_back(CountedRate(c.SuccessOnce()));
    row.push_back(std::to_string(c.errors));
    for (const auto& column : extra) {
      const auto cell = column.by_split.find(split);
      row.push_back(cell == column.by_split.end() ? "-" : cell->second);
    }
    rows.push_back(std::move(row));
  }
  // Column widths: the widest cell or title.
  std::vector<size_t> width(titles.size());
  for (size_t i = 0; i < titles.size(); ++i) width[i] = titles[i].size();
  for (const auto& row : rows) {
    for (size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  }
  const auto line = [&](const std::vector<std::string>& cells) {
    std::string out = "|";
    for (size_t i = 0; i < cells.size(); ++i) {
      const std::string pad(width[i] - cells[i].size(), ' ');
      // Names left-aligned, numbers right-aligned.
      out += " " + (i == 0 ? cells[i] + pad : pad + cells[i]) + " |";
    }
    return out + "\n";
  };
  std::string out = line(titles) + "|";
  for (size_t i = 0; i < titles.size(); ++i) {
    out += (i == 0 ? ":" : "") + std::string(width[i] + (i == 0 ? 1 : 1), '-') +
           (i == 0 ? "" : ":") + "|";
  }
  out += "\n";
  for (const auto& row : rows) out += line(row);
  return out;
}

}  // namespace wiser::runs

namespace wiser::runs {

ClampTotals CountClamped(const std::vector<EpisodeRecord>& records) {
  ClampTotals t;
  for (const EpisodeRecord& r : records) {
    if (!r.clamped || r.clamped->rows == 0) continue;
    ++t.episodes;
    t.rows += r.clamped->rows;
    for (int c = 0; c < kRecordActionSize; ++c) t.entries[c] += r.clamped->entries[c];
  }
  return t;
}

std::string ClampTotals::Text(int width) const {
  if (rows == 0) return "";
  std::string parts;
  width = std::clamp(width, 1, kRecordActionSize);
  const std::string entry = width == kRecordActionSize ? "joint " : "entry ";
  for (int c = 0; c < width; ++c) {
    if (entries[c] == 0) continue;
    parts += (parts.empty() ? "" : ", ") +
             (c == width - 1 ? std::string("gripper") : entry + std::to_string(c + 1)) + " in " +
             std::to_string(entries[c]);
  }
  return std::to_string(episodes) + (episodes == 1 ? " episode, " : " episodes, ") +
         std::to_string(rows) + (rows == 1 ? " action row (" : " action rows (") + parts + ")";
}

}  // namespace wiser::runs
