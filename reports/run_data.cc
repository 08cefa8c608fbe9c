#include "reports/run_data.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

namespace wiser::reports {
namespace fs = std::filesystem;

namespace {

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const nlohmann::json& EmptyObject() {
  static const nlohmann::json empty = nlohmann::json::object();
  return empty;
}

// Field accessors that name what is missing or mistyped.
const nlohmann::json& Required(const nlohmann::json& object, const char* key,
                               const std::string& where) {
  if (!object.is_object() || !object.contains(key)) {
    throw std::runtime_error(where + ": no '" + key + "'");
  }
  return object[key];
}

template <typename T>
T Get(const nlohmann::json& object, const char* key, const std::string& where) {
  const nlohmann::json& value = Required(object, key, where);
  try {
    return value.get<T>();
  } catch (const nlohmann::json::exception&) {
    throw std::runtime_error(where + ": '" + key + "' has the wrong type: " + value.dump());
  }
}

template <typename T>
T GetOr(const nlohmann::json& object, const char* key, T fallback, const std::string& where) {
  if (!object.is_object() || !object.contains(key) || object[key].is_null()) return fallback;
  return Get<T>(object, key, where);
}

Outcome ParseOutcome(const std::string& text, const std::string& where) {
  if (text == "success") return Outcome::kSuccess;
  if (text == "failure") return Outcome::kFailure;
  if (text == "error") return Outcome::kError;
  throw std::runtime_error(where + ": outcome '" + text +
                           "' is not valid; valid: success, failure, error");
}

}  // namespace

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "success";
    case Outcome::kFailure:
      return "failure";
    case Outcome::kError:
      return "error";
  }
  return "?";
}

std::string EpisodeRecord::Stem() const {
  char index_text[16];
  std::snprintf(index_text, sizeof index_text, "%02d", index);
  return split + "_" + category + "_" + index_text + "_ep" + std::to_string(episode);
}

const nlohmann::json& RunData::config() const {
  return header.contains("config") && header["config"].is_object() ? header["config"]
                                                                   : EmptyObject();
}

const nlohmann::json& RunData::context() const {
  return header.contains("context") && header["context"].is_object() ? header["context"]
                                                                     : EmptyObject();
}

EpisodeRecord ParseEpisodeRecord(const nlohmann::json& j, const std::string& where) {
  EpisodeRecord r;
  r.task_id = Get<std::string>(j, "task_id", where);
  r.split = Get<std::string>(j, "split", where);
  if (r.split != "train" && r.split != "test") {
    throw std::runtime_error(where + ": split '" + r.split + "' is not valid; valid: train, test");
  }
  r.category = Get<std::string>(j, "category", where);
  r.index = Get<int>(j, "index", where);
  if (r.index < 0 || r.index > 11) {
    throw std::runtime_error(where + ": index " + std::to_string(r.index) +
                             " is out of range; valid: 0..11");
  }
  r.episode = Get<int>(j, "episode", where);
  r.plan_index = GetOr<int>(j, "plan_index", 0, where);
  r.instruction = GetOr<std::string>(j, "instruction", "", where);
  r.cube_by_colour = Get<bool>(j, "cube_by_colour", where);
  r.picture_literal = Get<bool>(j, "picture_literal", where);
  r.outcome = ParseOutcome(Get<std::string>(j, "outcome", where), where);
  r.reason = GetOr<std::string>(j, "reason", "", where);
  if (j.contains("detail") && j["detail"].is_string()) {
    r.detail = j["detail"].get<std::string>();
  } else if (j.contains("detail") && !j["detail"].is_null()) {
    r.detail = j["detail"].dump();
  }
  const nlohmann::json& m = Required(j, "metrics", where);
  const std::string mwhere = where + " metrics";
  r.grasp = Get<bool>(m, "grasp", mwhere);
  r.reach = Get<bool>(m, "reach", mwhere);
  r.success = Get<bool>(m, "success", mwhere);
  // An error may end an episode at any step, so only success and failure
  // must agree with the final success flag.
  if (r.outcome != Outcome::kError && (r.outcome == Outcome::kSuccess) != r.success) {
    throw std::runtime_error(where + ": outcome '" + OutcomeName(r.outcome) +
                             "' contradicts metrics.success " + (r.success ? "true" : "false"));
  }
  r.has_diagnostics = m.contains("held_cube_end");
  if (r.has_diagnostics) {
    r.first_grasp_step = GetOr<int>(m, "first_grasp_step", -1, mwhere);
    r.held_cube_end = GetOr<int>(m, "held_cube_end", -1, mwhere);
    r.cube_nearest_picture = GetOr<int>(m, "cube_nearest_picture", -1, mwhere);
    r.steps = GetOr<int>(m, "steps", 0, mwhere);
    if (m.contains("cubes_moved_m")) {
      const auto moved = Get<std::vector<double>>(m, "cubes_moved_m", mwhere);
      if (moved.size() != r.cubes_moved_m.size()) {
        throw std::runtime_error(mwhere + ": 'cubes_moved_m' has " + std::to_string(moved.size()) +
                                 " values; valid: 4 (one per cube slot)");
      }
      std::copy(moved.begin(), moved.end(), r.cubes_moved_m.begin());
    }
  }
  if (j.contains("timing") && j["timing"].is_object()) {
    r.has_timing = true;
    r.wall_s = GetOr<double>(j["timing"], "wall_s", 0.0, where + " timing");
    if (r.steps == 0 && j.contains("actions") && j["actions"].is_array()) {
      r.steps = static_cast<int>(j["actions"].size());
    }
  }
  if (j.contains("queries") && j["queries"].is_array()) {
    for (const auto& q : j["queries"]) {
      if (q.is_object() && q.contains("latency_ms") && q["latency_ms"].is_number()) {
        r.latencies_ms.push_back(q["latency_ms"].get<double>());
      }
    }
  }
  return r;
}

RunData LoadRun(const std::string& dir) {
  RunData run;
  run.dir = dir;
  fs::path path(dir);
  run.name = (path.has_filename() ? path : path.parent_path()).filename().string();
  const fs::path header_path = path / "run.json";
  if (!fs::is_directory(path)) {
    throw std::runtime_error("run '" + dir + "': no such folder");
  }
  if (!fs::is_regular_file(header_path)) {
    throw std::runtime_error(
        "run '" + dir + "': no run.json (not a run folder; `wiser eval --run-dir` writes one)");
  }
  try {
    run.header = nlohmann::json::parse(ReadFile(header_path));
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("run '" + dir + "': run.json is not valid JSON: " + e.what());
  }
  if (!run.header.is_object()) {
    throw std::runtime_error("run '" + dir + "': run.json is not a JSON object");
  }
  const nlohmann::json schema = run.header.value("schema_version", nlohmann::json());
  if (!schema.is_number_integer() || schema.get<int>() != kRunSchemaVersion) {
    throw std::runtime_error("run '" + dir + "': run.json schema_version " +
                             (schema.is_null() ? std::string("(absent)") : schema.dump()) +
                             " is not supported; this wiser reads version " +
                             std::to_string(kRunSchemaVersion));
  }
  const nlohmann::json& context = run.context();
  if (context.contains("planned_episodes") && context["planned_episodes"].is_number_integer()) {
    run.planned_episodes = context["planned_episodes"].get<int>();
  }

  const fs::path episodes = path / "episodes.jsonl";
  if (fs::exists(episodes)) {
    const std::string text = ReadFile(episodes);
    std::set<std::string> seen;
    size_t pos = 0;
    int line_no = 0;
    while (pos < text.size()) {
      const size_t end = text.find('\n', pos);
      ++line_no;
      const std::string where = "run '" + dir + "': episodes.jsonl line " + std::to_string(line_no);
      if (end == std::string::npos) {
        run.problems.push_back("episodes.jsonl line " + std::to_string(line_no) +
                               " is torn (no newline); dropped");
        break;
      }
      nlohmann::json record;
      try {
        record = nlohmann::json::parse(text.begin() + pos, text.begin() + end);
      } catch (const nlohmann::json::exception&) {
        run.problems.push_back("episodes.jsonl line " + std::to_string(line_no) +
                               " is not JSON; it and what follows are dropped");
        break;
      }
      pos = end + 1;
      EpisodeRecord r = ParseEpisodeRecord(record, where);
      const std::string key = r.task_id + "#" + std::to_string(r.episode);
      if (!seen.insert(key).second) {
        run.problems.push_back("episodes.jsonl line " + std::to_string(line_no) +
                               " repeats episode " + key + "; the first record is kept");
        continue;
      }
      run.records.push_back(std::move(r));
    }
  }

  const fs::path replay = path / "replay.json";
  if (fs::is_regular_file(replay)) {
    try {
      nlohmann::json verdict = nlohmann::json::parse(ReadFile(replay));
      if (verdict.is_object()) {
        run.replay = std::move(verdict);
      } else {
        run.problems.push_back("replay.json is not a JSON object; treated as not replayed");
      }
    } catch (const nlohmann::json::exception&) {
      run.problems.push_back("replay.json is not valid JSON; treated as not replayed");
    }
  }
  return run;
}

}  // namespace wiser::reports
