#include "benchmark/cli/task_flags.h"

#include <sstream>

#include "tasks/asset_pack.h"

namespace wiser::benchmark {

void TaskFlags::Register(FlagParser& flags, const std::string& default_split) {
  split = default_split;
  flags.AddString("catalog", &catalog, "task catalog JSON (empty: the bundled tasks/catalog.json)");
  flags.AddString("assets", &assets,
                  "folder of an original WISER asset pack (configs/, images/), used instead of "
                  "the catalog");
  flags.AddChoice("split", &split, "which split's tasks", {"train", "test", "both"});
  flags.AddString("categories", &categories, "comma-separated category names (empty: all)");
  flags.AddString("filter", &filter,
                  "regex searched in task ids split/category/index (empty: all)");
  flags.AddString("picture-cache", &picture_cache,
                  "folder for generated pictures (default: $XDG_CACHE_HOME/wiser/pictures, else "
                  "~/.cache/wiser/pictures)");
}

tasks::Catalog TaskFlags::Load() const {
  if (!assets.empty() && !catalog.empty()) {
    throw UsageError("--catalog and --assets are exclusive; give one");
  }
  if (!assets.empty()) return tasks::LoadAssetPack(assets);
  return tasks::LoadCatalog(catalog.empty() ? tasks::BundledCatalogPath() : catalog);
}

std::vector<const tasks::Task*> TaskFlags::SelectOrExplain(const tasks::Catalog& catalog) const {
  const tasks::TaskSelection selection = Selection();
  std::vector<const tasks::Task*> selected;
  try {
    selected = tasks::SelectTasks(catalog, selection);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  if (!selected.empty()) return selected;
  std::string what = "--split " + split + ", " +
                     (categories.empty() ? "every category" : "--categories " + categories) + ", " +
                     (filter.empty() ? "no filter" : "--filter '" + filter + "'");
  std::string hint;
  if (selection.split) {
    tasks::TaskSelection both = selection;
    both.split.reset();
    const size_t n = tasks::SelectTasks(catalog, both).size();
    if (n > 0) {
      hint = "; with --split both it matches " + std::to_string(n) + (n == 1 ? " task" : " tasks");
    }
  }
  throw UsageError("no task matches the selection (" + what + "; the filter is searched in ids " +
                   "such as test/animal/4, split/category/index)" + hint);
}

tasks::TaskSelection TaskFlags::Selection() const {
  tasks::TaskSelection selection;
  try {
    selection.split = tasks::ParseSplitSelection(split);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--split: ") + e.what());
  }
  std::stringstream list(categories);
  std::string item;
  while (std::getline(list, item, ',')) {
    if (!item.empty()) selection.categories.push_back(item);
  }
  selection.filter = filter;
  return selection;
}

}  // namespace wiser::benchmark
