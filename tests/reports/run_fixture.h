// Synthetic run folders for the reports tests: the run.json and
// episodes.jsonl formats of benchmark/run_log.h with made-up numbers, so the
// tests need no simulator. Each test writes into its own temporary folder.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace wiser::reports::testing {

inline const std::vector<std::string>& Categories() {
  static const std::vector<std::string> names = {
      "country",     "number",      "animal",      "logo",      "fruit",        "vegetable",
      "food",        "electronics", "instruments", "furniture", "sports",       "vehicles",
      "clothing",    "tools",       "landscape",   "shapes",    "traffic_sign", "animal_extra",
      "kitchenware", "weather",     "num_extra",   "building",  "office",       "food_extra"};
  return names;
}

// A fresh, empty folder under the test temporary directory, named after the
// running test and `name`.
inline std::string FreshDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "wiser_reports" /
                                    (std::string(info->test_suite_name()) + "." + info->name()) /
                                    name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// run.json of a standard-protocol expert run (privileged, catalog
// wiser-catalog-1) planning `planned` episodes.
inline nlohmann::json Header(const std::string& label, int planned = 576, bool privileged = false) {
  nlohmann::json parameters = {{"backend", "test-backend"}};
  if (privileged) parameters["privileged"] = true;
  return {{"schema_version", 1},
          {"config",
           {{"policy", privileged ? "expert" : "socket"},
            {"label", label},
            {"catalog_version", "wiser-catalog-1"},
            {"selection", {{"split", "both"}, {"categories", ""}, {"filter", ""}}},
            {"rounds", 1},
            {"seed", 0},
            {"replan_steps_flag", 0},
            {"episode_steps", 120},
            {"cameras", {{"main", {448, 224}}, {"wrist", {128, 128}}}},
            {"shard", "0/1"}}},
          {"operational", {{"jobs", 1}}},
          {"context",
           {{"wiser_version", "0.1.0"},
            {"git_revision", "abc123"},
            {"date", "2025-01-02T03:04:05Z"},
            {"host", "testhost"},
            {"planned_episodes", planned},
            {"replan_steps", 20},
            {"policy",
             {{"name", privileged ? "expert" : "socket"},
              {"protocol", privileged ? "builtin" : "openpi-websocket/1"},
              {"endpoint", ""},
              {"metadata", {{"model", "tiny-vla"}}},
              {"parameters", parameters}}}}}};
}

// One episode record. outcome: "success", "failure" or "error".
inline nlohmann::json Record(const std::string& split, const std::string& category, int index,
                             const std::string& outcome, int plan_index = 0) {
  const bool success = outcome == "success";
  const int cube = index / 3;
  nlohmann::json moved = {0.0001, 0.0001, 0.0001, 0.0001};
  moved[cube] = success ? 0.2 : 0.0001;
  nlohmann::json metrics = {{"grasp", success},
                            {"reach", success},
                            {"success", success},
                            {"success_once", success},
                            {"first_grasp_step", success ? 46 : -1},
                            {"held_cube_end", success ? cube : -1},
                            {"cube_nearest_picture", success ? index % 3 : 0},
                            {"tcp_nearest_picture", index % 3},
                            {"cube_to_goal_m", success ? 0.004 : 0.2},
                            {"tcp_to_goal_m", success ? 0.01 : 0.25},
                            {"cubes_moved_m", moved},
                            {"steps", 120},
                            {"step_flags", {{"grasp", ""}, {"reach", ""}, {"success", ""}}}};
  nlohmann::json r = {{"task_id", split + "/" + category + "/" + std::to_string(index)},
                      {"split", split},
                      {"category", category},
                      {"index", index},
                      {"episode", 0},
                      {"plan_index", plan_index},
                      {"seed", 7},
                      {"instruction", "Pick up the red cube and place it onto the flag."},
                      {"cube_by_colour", index % 2 == 0},
                      {"picture_literal", (index / 2) % 2 == 0},
                      {"outcome", outcome},
                      {"reason", outcome == "error" ? "step_timeout" : ""},
                      {"detail", outcome == "error" ? "no reply within 30 s" : ""},
                      {"replan_steps", 20},
                      {"start_joints", {0, 0, 0, 0, 0, 0, 0, 0.04, 0.04}},
                      {"actions", nlohmann::json::array()},
                      {"metrics", metrics},
                      {"final_state_hash", "00ff"},
                      {"queries",
                       {{{"step", 0}, {"rows", 20}, {"latency_ms", 10.0 + index}},
                        {{"step", 20}, {"rows", 20}, {"latency_ms", 30.0}}}},
                      {"timing",
                       {{"wall_s", 2.0},
                        {"policy_s", 0.1},
                        {"render_s", 0.5},
                        {"physics_s", 1.0},
                        {"env_steps_per_s", 60.0}}}};
  return r;
}

// Every task of both splits once: successes where success(split, category
// number, index) says so.
template <typename Pattern>
std::vector<nlohmann::json> StandardRecords(Pattern success) {
  std::vector<nlohmann::json> records;
  int plan = 0;
  for (const char* split : {"train", "test"}) {
    for (size_t c = 0; c < Categories().size(); ++c) {
      for (int i = 0; i < 12; ++i) {
        records.push_back(Record(
            split, Categories()[c], i,
            success(std::string(split), static_cast<int>(c), i) ? "success" : "failure", plan++));
      }
    }
  }
  return records;
}

inline void WriteJson(const std::string& path, const nlohmann::json& value) {
  std::ofstream(path) << value.dump(2) << "\n";
}

inline void WriteRun(const std::string& dir, const nlohmann::json& header,
                     const std::vector<nlohmann::json>& records) {
  std::filesystem::create_directories(dir);
  WriteJson(dir + "/run.json", header);
  std::ofstream out(dir + "/episodes.jsonl");
  for (const auto& r : records) out << r.dump() << "\n";
}

// A replay.json verdict as `wiser replay` writes it.
inline void WriteReplay(const std::string& dir, const std::string& verdict, int episodes,
                        const std::string& revision) {
  WriteJson(dir + "/replay.json", {{"schema_version", 1},
                                   {"verdict", verdict},
                                   {"episodes", episodes},
                                   {"verified", verdict == "verified" ? episodes : 0},
                                   {"unverifiable", 0},
                                   {"mismatches", nlohmann::json::array()},
                                   {"problems", nlohmann::json::array()},
                                   {"context", {{"git_revision", revision}}}});
}

}  // namespace wiser::reports::testing
