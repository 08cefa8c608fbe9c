#include "runs/episode_record.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "runs/json_fields.h"

namespace wiser::runs {
namespace {

const std::set<std::string> kRecordKeys = {"task_id",
                                           "split",
                                           "category",
                                           "index",
                                           "episode",
                                           "plan_index",
                                           "seed",
                                           "instruction",
                                           "cube_by_colour",
                                           "picture_literal",
                                           "attempt",
                                           "outcome",
                                           "reason",
                                           "detail",
                                           "replan_steps",
                                           "start_joints",
                                           "actions",
                                           "mode_actions",
                                           "ik_failures",
                                           "clamped",
                                           "metrics",
                                           "final_state_hash",
                                           "queries",
                                           "timing"};
const std::set<std::string> kMetricKeys = {"grasp",
                                           "reach",
                                           "success",
                                           "success_once",
                                           "first_grasp_step",
                                           "held_cube_end",
                                           "cube_nearest_picture",
                                           "tcp_nearest_picture",
                                           "cube_to_goal_m",
                                           "tcp_to_goal_m",
                                           "cubes_moved_m",
                                           "steps",
                                           "step_flags"};

RecordMetrics ParseMetrics(const FieldReader& m) {
  RecordMetrics r;
  r.grasp = m.Required<bool>("grasp");
  r.reach = m.Required<bool>("reach");
  r.success = m.Required<bool>("success");
  r.has_diagnostics = m.Has("held_cube_end");
  if (r.has_diagnostics) {
    r.success_once = m.Optional<bool>("success_once", false);
    r.first_grasp_step = m.Optional<int>("first_grasp_step", -1);
    r.held_cube_end = m.Optional<int>("held_cube_end", -1);
    r.cube_nearest_picture = m.Optional<int>("cube_nearest_picture", -1);
    r.tcp_nearest_picture = m.Optional<int>("tcp_nearest_picture", -1);
    r.cube_to_goal_m = m.Number("cube_to_goal_m", 0);
    r.tcp_to_goal_m = m.Number("tcp_to_goal_m", 0);
    r.steps = m.Optional<int>("steps", 0);
    if (m.Has("cubes_moved_m")) {
      const auto moved = m.Required<std::vector<double>>("cubes_moved_m");
      if (moved.size() != r.cubes_moved_m.size()) {
        m.Fail("'cubes_moved_m' has " + std::to_string(moved.size()) +
               " values; valid: " + std::to_string(kRecordCubes) + " (one per cube slot)");
      }
      std::copy(moved.begin(), moved.end(), r.cubes_moved_m.begin());
    }
    if (m.Has("step_flags")) {
      const FieldReader flags = m.Object("step_flags");
      r.grasp_flags = flags.Optional<std::string>("grasp", "");
      r.reach_flags = flags.Optional<std::string>("reach", "");
      r.success_flags = flags.Optional<std::string>("success", "");
    }
  }
  r.extra = m.Rest(kMetricKeys);
  return r;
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

Outcome ParseOutcome(const std::string& text) {
  if (text == "success") return Outcome::kSuccess;
  if (text == "failure") return Outcome::kFailure;
  if (text == "error") return Outcome::kError;
  throw std::invalid_argument("outcome '" + text +
                              "' is not valid; valid: success, failure, error");
}

nlohmann::json RecordMetrics::ToJson() const {
  nlohmann::json j = {{"grasp", grasp}, {"reach", reach}, {"success", success}};
  if (has_diagnostics) {
    j["success_once"] = success_once;
    j["first_grasp_step"] = first_grasp_step;
    j["held_cube_end"] = held_cube_end;
    j["cube_nearest_picture"] = cube_nearest_picture;
    j["tcp_nearest_picture"] = tcp_nearest_picture;
    j["cube_to_goal_m"] = cube_to_goal_m;
    j["tcp_to_goal_m"] = tcp_to_goal_m;
    j["cubes_moved_m"] = cubes_moved_m;
    j["steps"] = steps;
    j["step_flags"] = {{"grasp", grasp_flags}, {"reach", reach_flags}, {"success", success_flags}};
  }
  AddRest(extra, &j);
  return j;
}

std::string EpisodeKey(const std::string& task_id, int episode) {
  return task_id + "#" + std::to_string(episode);
}

std::string EpisodeStem(const std::string& split, const std::string& category, int index,
                        int episode) {
  char index_text[16];
  std::snprintf(index_text, sizeof index_text, "%02d", index);
  return split + "_" + category + "_" + index_text + "_ep" + std::to_string(episode);
}

std::string EpisodeRecord::Key() const { return EpisodeKey(task_id, episode); }

std::string EpisodeRecord::Stem() const { return EpisodeStem(split, category, index, episode); }

nlohmann::json EpisodeRecord::ToJson() const {
  nlohmann::json j = {{"task_id", task_id},
                      {"split", split},
                      {"category", category},
                      {"index", index},
                      {"episode", episode},
                      {"plan_index", plan_index},
                      {"seed", seed},
                      {"instruction", instruction},
                      {"cube_by_colour", cube_by_colour},
                      {"picture_literal", picture_literal},
                      {"attempt", attempt},
                      {"outcome", OutcomeName(outcome)},
                      {"reason", reason},
                      {"detail", detail},
                      {"actions", actions},
                      {"metrics", metrics.ToJson()}};
  if (!mode_actions.empty()) j["mode_actions"] = mode_actions;
  if (ik_failures) j["ik_failures"] = *ik_failures;
  if (replan_steps) j["replan_steps"] = *replan_steps;
  if (start_joints) j["start_joints"] = *start_joints;
  if (!final_state_hash.empty()) j["final_state_hash"] = final_state_hash;
  nlohmann::json list = nlohmann::json::array();
  for (const QueryRecord& q : queries) {
    nlohmann::json query = {{"step", q.step}, {"rows", q.rows}, {"latency_ms", q.latency_ms}};
    if (!q.timing.is_null()) query["timing"] = q.timing;
    list.push_back(std::move(query));
  }
  j["queries"] = std::move(list);
  if (timing) {
    j["timing"] = {{"wall_s", timing->wall_s},
                   {"policy_s", timing->policy_s},
                   {"render_s", timing->render_s},
                   {"physics_s", timing->physics_s},
                   {"env_steps_per_s", timing->env_steps_per_s}};
  }
  if (clamped) {
    j["clamped"] = {{"rows", clamped->rows},
                    {"entries", std::vector<int>(clamped->entries.begin(), clamped->entries.end())}};
  }
  AddRest(extra, &j);
  return j;
}

EpisodeRecord EpisodeRecord::FromJson(const nlohmann::json& json, const std::string& where) {
  const FieldReader f(json, where);
  EpisodeRecord r;
  r.task_id = f.Required<std::string>("task_id");
  r.split = f.Required<std::string>("split");
  if (r.split != "train" && r.split != "test") {
    f.Fail("split '" + r.split + "' is not valid; valid: train, test");
  }
  r.category = f.Required<std::string>("category");
  r.index = f.Required<int>("index");
  if (r.index < 0 || r.index > 11) {
    f.Fail("index " + std::to_string(r.index) + " is out of range; valid: 0..11");
  }
  const std::string expected_id = r.split + "/" + r.category + "/" + std::to_string(r.index);
  if (r.task_id != expected_id) {
    f.Fail("task_id '" + r.task_id + "' disagrees with split/category/index ('" + expected_id +
           "')");
  }
  r.episode = f.Required<int>("episode");
  r.plan_index = f.Optional<int>("plan_index", 0);
  r.seed = f.Optional<std::uint64_t>("seed", 0);
  r.instruction = f.Optional<std::string>("instruction", "");
  r.cube_by_colour = f.Required<bool>("cube_by_colour");
  r.picture_literal = f.Required<bool>("picture_literal");
  r.attempt = f.Optional<int>("attempt", 1);
  if (r.attempt < 1) f.Fail("attempt " + std::to_string(r.attempt) + " is invalid; valid: >= 1");
  try {
    r.outcome = ParseOutcome(f.Required<std::string>("outcome"));
  } catch (const std::invalid_argument& e) {
    f.Fail(e.what());
  }
  r.reason = f.Optional<std::string>("reason", "");
  if (f.Has("detail")) {
    const nlohmann::json& detail = f.Raw("detail");
    r.detail = detail.is_string() ? detail.get<std::string>() : CanonicalJson(detail);
  }
  r.metrics = ParseMetrics(f.Object("metrics"));
  // An error may end an episode at any step, so only success and failure
  // must agree with the final success flag.
  if (r.outcome != Outcome::kError && (r.outcome == Outcome::kSuccess) != r.metrics.success) {
    f.Fail("outcome '" + std::string(OutcomeName(r.outcome)) + "' contradicts metrics.success " +
           (r.metrics.success ? "true" : "false"));
  }
  r.replan_steps = f.Maybe<int>("replan_steps");
  r.start_joints = f.Maybe<std::vector<double>>("start_joints");
  if (r.start_joints && r.start_joints->size() != kRecordJoints) {
    f.Fail("start_joints has " + std::to_string(r.start_joints->size()) +
           " numbers; valid: " + std::to_string(kRecordJoints));
  }
  if (f.Has("actions")) {
    const nlohmann::json& actions = f.Raw("actions");
    if (!actions.is_array()) f.Fail("'actions' must be a list of actions");
    r.actions.reserve(actions.size());
    for (size_t i = 0; i < actions.size(); ++i) {
      const nlohmann::json& a = actions[i];
      if (!a.is_array() || a.size() != kRecordActionSize) {
        f.Fail("action " + std::to_string(i) + " must hold " + std::to_string(kRecordActionSize) +
               " numbers");
      }
      std::array<double, kRecordActionSize> row{};
      for (int c = 0; c < kRecordActionSize; ++c) {
        if (!a[c].is_number()) {
          f.Fail("action " + std::to_string(i) + " column " + std::to_string(c) +
                 " is not a number: " + CanonicalJson(a[c]));
        }
        row[c] = a[c].get<double>();
      }
      r.actions.push_back(row);
    }
  }
  if (f.Has("mode_actions")) {
    const nlohmann::json& rows = f.Raw("mode_actions");
    if (!rows.is_array() || rows.size() != r.actions.size()) {
      f.Fail("'mode_actions' must be a list of one row per action (" +
             std::to_string(r.actions.size()) + ")");
    }
    for (size_t i = 0; i < rows.size(); ++i) {
      const nlohmann::json& a = rows[i];
      const size_t width = rows[0].is_array() ? rows[0].size() : 0;
      if (!a.is_array() || a.size() != width || width == 0 || width > kRecordActionSize) {
        f.Fail("mode action " + std::to_string(i) + " must hold as many numbers as row 0 (1.." +
               std::to_string(kRecordActionSize) + ")");
      }
      std::vector<double> row(width);
      for (size_t c = 0; c < width; ++c) {
        if (!a[c].is_number()) {
          f.Fail("mode action " + std::to_string(i) + " column " + std::to_string(c) +
                 " is not a number: " + CanonicalJson(a[c]));
        }
        row[c] = a[c].get<double>();
      }
      r.mode_actions.push_back(std::move(row));
    }
  }
  r.ik_failures = f.Maybe<int>("ik_failures");
  r.final_state_hash = f.Optional<std::string>("final_state_hash", "");
  if (f.Has("queries")) {
    const nlohmann::json& queries = f.Raw("queries");
    if (!queries.is_array()) f.Fail("'queries' must be a list");
    for (size_t i = 0; i < queries.size(); ++i) {
      const FieldReader q(queries[i], where + " query " + std::to_string(i));
      QueryRecord query;
      query.step = q.Optional<int>("step", 0);
      query.rows = q.Optional<int>("rows", 0);
      query.latency_ms = q.Number("latency_ms", 0);
      if (q.Has("timing")) query.timing = q.Raw("timing");
      r.queries.push_back(std::move(query));
    }
  }
  if (f.Has("timing")) {
    const FieldReader t = f.Object("timing");
    EpisodeTiming timing;
    timing.wall_s = t.Number("wall_s", 0);
    timing.policy_s = t.Number("policy_s", 0);
    timing.render_s = t.Number("render_s", 0);
    timing.physics_s = t.Number("physics_s", 0);
    timing.env_steps_per_s = t.Number("env_steps_per_s", 0);
    r.timing = timing;
  }
  if (f.Has("clamped")) {
    const FieldReader c = f.Object("clamped");
    ClampCounts clamped;
    clamped.rows = c.Required<int>("rows");
    const std::vector<int> entries = c.Required<std::vector<int>>("entries");
    if (entries.size() != kRecordActionSize) {
      f.Fail("clamped.entries has " + std::to_string(entries.size()) +
             " numbers; valid: " + std::to_string(kRecordActionSize));
    }
    std::copy(entries.begin(), entries.end(), clamped.entries.begin());
    r.clamped = clamped;
  }
  r.extra = f.Rest(kRecordKeys);
  return r;
}

}  // namespace wiser::runs
