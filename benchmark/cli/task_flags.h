// Flags shared by every command that takes tasks: where the tasks come from
// (our catalog or an original asset pack) and which of them to run.
#pragma once

#include <string>
#include <vector>

#include "benchmark/cli/cli_flags.h"
#include "tasks/catalog.h"
#include "tasks/pictures.h"
#include "tasks/task_selection.h"

namespace wiser::benchmark {

struct TaskFlags {
  std::string catalog;  // empty: the bundled catalog
  std::string assets;   // an original WISER asset pack, instead of the catalog
  std::string split = "both";
  std::string categories;  // comma-separated
  std::string filter;
  std::string picture_cache = tasks::DefaultPictureCache();

  void Register(FlagParser& flags, const std::string& default_split = "both");
  // Loads the catalog or the asset pack. Throws UsageError for bad
  // selections and std::runtime_error for catalogs that fail validation.
  tasks::Catalog Load() const;
  tasks::TaskSelection Selection() const;
  // The tasks of the selection; throws UsageError if none matches, naming the
  // split, categories and filter (and how many tasks the filter matches with
  // --split both, when that would find some).
  std::vector<const tasks::Task*> SelectOrExplain(const tasks::Catalog& catalog) const;
};

}  // namespace wiser::benchmark
