#include "benchmark/work_selection.h"

#include <map>
#include <set>
#include <string>

namespace wiser::benchmark {
namespace {

std::string KeyOf(const EpisodeJob& job) {
  return runs::EpisodeKey(job.task->id.ToString(), job.episode);
}

}  // namespace

WorkSelection SelectWork(const std::vector<EpisodeJob>& plan,
                         const std::vector<runs::EpisodeRecord>& held, bool retry_errors) {
  std::map<std::string, const runs::EpisodeRecord*> latest;
  for (const runs::EpisodeRecord& r : held) latest[r.Key()] = &r;
  WorkSelection selection;
  for (EpisodeJob job : plan) {
    const auto it = latest.find(KeyOf(job));
    if (it == latest.end()) {
      selection.todo.push_back(job);
    } else if (it->second->outcome == runs::Outcome::kError && retry_errors) {
      job.attempt = it->second->attempt + 1;
      selection.todo.push_back(job);
      ++selection.retried;
    } else {
      ++selection.kept;
    }
  }
  return selection;
}

int CountMissing(const std::vector<EpisodeJob>& plan,
                 const std::vector<runs::EpisodeRecord>& records) {
  std::set<std::string> recorded;
  for (const runs::EpisodeRecord& r : records) recorded.insert(r.Key());
  int missing = 0;
  for (const EpisodeJob& job : plan) missing += recorded.count(KeyOf(job)) == 0;
  return missing;
}

}  // namespace wiser::benchmark
