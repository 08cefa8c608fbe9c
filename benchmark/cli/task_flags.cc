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
  flags.AddString("picture-cache", &picture_cache, "folder for generated pictures");
}

tasks::Catalog TaskFlags::Load() const {
  if (!assets.empty() && !catalog.empty()) {
    throw UsageError("--catalog and --assets are exclusive; give one");
  }
  if (!assets.empty()) return tasks::LoadAssetPack(assets);
  return tasks::LoadCatalog(catalog.empty() ? tasks::BundledCatalogPath() : catalog);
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
