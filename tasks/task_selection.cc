#include "tasks/task_selection.h"

#include <algorithm>
#include <regex>
#include <stdexcept>

namespace wiser::tasks {

std::optional<Split> ParseSplitSelection(const std::string& text) {
  if (text == "both") return std::nullopt;
  if (text == "train") return Split::kTrain;
  if (text == "test") return Split::kTest;
  throw std::invalid_argument("split '" + text + "' is invalid; valid: train, test, both");
}

std::vector<const Task*> SelectTasks(const Catalog& catalog, const TaskSelection& selection) {
  const std::vector<std::string> names = catalog.CategoryNames();
  for (const auto& category : selection.categories) {
    if (std::find(names.begin(), names.end(), category) == names.end()) {
      std::string valid;
      for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
      throw std::invalid_argument("unknown category '" + category + "'; valid: " + valid);
    }
  }
  std::optional<std::regex> pattern;
  if (!selection.filter.empty()) {
    try {
      pattern.emplace(selection.filter, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw std::invalid_argument("filter '" + selection.filter +
                                  "' is not a valid regex: " + e.what());
    }
  }
  std::vector<const Task*> tasks;
  for (const Scene& scene : catalog.scenes) {
    if (selection.split && scene.split != *selection.split) continue;
    if (!selection.categories.empty() &&
        std::find(selection.categories.begin(), selection.categories.end(), scene.category) ==
            selection.categories.end()) {
      continue;
    }
    for (const Task& task : scene.tasks) {
      if (pattern && !std::regex_search(task.id.ToString(), *pattern)) continue;
      tasks.push_back(&task);
    }
  }
  return tasks;
}

}  // namespace wiser::tasks
