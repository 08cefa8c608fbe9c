// Selecting tasks from a catalog by split, category and task-id pattern, as
// every command that runs tasks does (--split, --categories, --filter).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "tasks/catalog.h"

namespace wiser::tasks {

struct TaskSelection {
  std::optional<Split> split;           // empty: both splits
  std::vector<std::string> categories;  // empty: all
  std::string filter;  // ECMAScript regex searched in "split/category/index"; empty: all
};

// Parses "train", "test" or "both"; throws std::invalid_argument naming the
// value and the valid ones.
std::optional<Split> ParseSplitSelection(const std::string& text);

// The selected tasks in catalog order (category, then train before test,
// then index). Throws std::invalid_argument for an unknown category (listing
// the valid ones) or a bad regex (naming it).
std::vector<const Task*> SelectTasks(const Catalog& catalog, const TaskSelection& selection);

}  // namespace wiser::tasks
