#include "reports/run_data.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "reports/run_summary.h"
#include "tests/reports/run_fixture.h"

namespace wiser::reports {
namespace {

using testing::FreshDir;
using testing::Header;
using testing::Record;
using testing::StandardRecords;
using testing::WriteJson;
using testing::WriteRun;

std::string LoadError(const std::string& dir) {
  try {
    LoadRun(dir);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

ReportOptions Options() {
  ReportOptions o;
  o.catalog_version = "wiser-catalog-1";
  o.git_revision = "abc123";
  return o;
}

TEST(LoadRunTest, MissingRunJsonIsNamed) {
  const std::string dir = FreshDir("empty");
  EXPECT_EQ(LoadError(dir),
            "run '" + dir + "': no run.json (not a run folder; `wiser eval --run-dir` writes one)");
  EXPECT_EQ(LoadError(dir + "/nope"), "run '" + dir + "/nope': no such folder");
}

TEST(LoadRunTest, OtherSchemaVersionIsRefused) {
  const std::string dir = FreshDir("v3");
  nlohmann::json header = Header("v3");
  header["schema_version"] = 3;
  WriteRun(dir, header, {});
  EXPECT_EQ(LoadError(dir), "run '" + dir +
                                "': run.json schema_version 3 is not supported; this wiser reads "
                                "versions 1 to 2");
  header.erase("schema_version");
  WriteRun(dir, header, {});
  EXPECT_EQ(LoadError(dir), "run '" + dir +
                                "': run.json schema_version (absent) is not supported; this wiser "
                                "reads versions 1 to 2");
}

TEST(LoadRunTest, InvalidJsonAndBadRecordsAreNamed) {
  const std::string dir = FreshDir("bad");
  std::ofstream(dir + "/run.json") << "{not json";
  EXPECT_NE(LoadError(dir).find("run '" + dir + "': run.json is not valid JSON"),
            std::string::npos);
  nlohmann::json record = Record("test", "animal", 4, "success");
  record.erase("outcome");
  WriteRun(dir, Header("bad", 1), {record});
  EXPECT_EQ(LoadError(dir), "run '" + dir + "': episodes.jsonl line 1: no 'outcome'");
  record["outcome"] = "skipped?";
  WriteRun(dir, Header("bad", 1), {record});
  EXPECT_EQ(LoadError(dir), "run '" + dir +
                                "': episodes.jsonl line 1: outcome 'skipped?' is not valid; "
                                "valid: success, failure, error");
  record["outcome"] = "failure";  // but metrics.success is true
  WriteRun(dir, Header("bad", 1), {record});
  EXPECT_EQ(LoadError(dir), "run '" + dir +
                                "': episodes.jsonl line 1: outcome 'failure' contradicts "
                                "metrics.success true");
}

// The reader's problems (tests/runs/run_folder_test.cc) reach the reports as
// warnings, beside an unreadable replay.json.
TEST(LoadRunTest, TornLinesRepeatsAndABadReplayAreWarnings) {
  const std::string dir = FreshDir("torn");
  WriteRun(dir, Header("torn", 3),
           {Record("test", "animal", 0, "success"), Record("test", "animal", 0, "failure")});
  std::ofstream(dir + "/episodes.jsonl", std::ios::app) << "{\"task_id\": \"test/anim";
  std::ofstream(dir + "/replay.json") << "[1, 2]";
  const RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_EQ(s.episodes(), 1);
  EXPECT_EQ(s.warnings,
            (std::vector<std::string>{
                "episodes.jsonl line 2 repeats episode test/animal/0#0; the first record is kept",
                "episodes.jsonl line 3 is torn (no newline); dropped",
                "replay.json is not a JSON object; treated as not replayed"}));
}

TEST(LoadRunTest, UnstartedErrorRecordsParse) {
  const std::string dir = FreshDir("unstarted");
  const nlohmann::json record = {
      {"task_id", "test/animal/4"},
      {"split", "test"},
      {"category", "animal"},
      {"index", 4},
      {"episode", 0},
      {"plan_index", 0},
      {"seed", 1},
      {"instruction", "x"},
      {"cube_by_colour", true},
      {"picture_literal", false},
      {"outcome", "error"},
      {"reason", "connect_failed"},
      {"detail", "refused"},
      {"actions", nlohmann::json::array()},
      {"metrics", {{"grasp", false}, {"reach", false}, {"success", false}}},
      {"queries", nlohmann::json::array()}};
  WriteRun(dir, Header("unstarted", 1), {record});
  const RunData run = LoadRun(dir);
  ASSERT_EQ(run.records.size(), 1u);
  EXPECT_FALSE(run.records[0].metrics.has_diagnostics);
  EXPECT_FALSE(run.records[0].timing.has_value());
  EXPECT_EQ(run.records[0].Stem(), "test_animal_04_ep0");
  EXPECT_EQ(ClassifyEpisode(run.records[0]), FailureMode::kError);
}

TEST(SummarizeTest, IncompleteAndOtherCatalogAreExclusions) {
  const std::string dir = FreshDir("partial");
  nlohmann::json header = Header("partial", 10);
  header["config"]["catalog_version"] = "wiser-catalog-0";
  header["context"]["command_line"] = {"wiser", "eval", "--filter", "^test/animal/0$"};
  WriteRun(dir, header, {Record("test", "animal", 0, "success")});
  const RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_FALSE(s.comparable());
  ASSERT_EQ(s.exclusions.size(), 2u);
  EXPECT_EQ(s.exclusions[0],
            "incomplete: 1 of 10 planned episodes recorded; resume it first: wiser eval --filter "
            "'^test/animal/0$'");
  EXPECT_EQ(s.exclusions[1],
            "other catalog: the run used catalog version 'wiser-catalog-0', this catalog is "
            "'wiser-catalog-1'");
}

TEST(SummarizeTest, SubsetRunIsCompleteButNotStandard) {
  const std::string dir = FreshDir("subset");
  nlohmann::json header = Header("subset", 2);
  header["config"]["selection"] = {{"split", "test"}, {"categories", "animal"}, {"filter", ""}};
  header["config"]["cameras"]["wrist"] = {224, 224};
  WriteRun(dir, header,
           {Record("test", "animal", 0, "success", 0), Record("test", "animal", 1, "failure", 1)});
  const RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_TRUE(s.comparable());
  EXPECT_FALSE(s.standard());
  const std::vector<std::string> expected = {
      "split 'test' (standard: both)", "categories 'animal' (standard: all)",
      "wrist camera [224,224] (standard: [128,128])",
      "2 episodes (standard: 576, every task of both splits once)"};
  EXPECT_EQ(s.deviations, expected);
}

TEST(SummarizeTest, ErrorsCountAsFailuresInEveryRate) {
  const std::string dir = FreshDir("errors");
  nlohmann::json error = Record("train", "animal", 1, "error", 1);
  error["metrics"]["grasp"] = true;  // grasping when the policy went silent
  error["metrics"]["reach"] = true;
  WriteRun(dir, Header("errors", 3),
           {Record("train", "animal", 0, "success", 0), error,
            Record("train", "animal", 2, "failure", 2)});
  const RunSummary s = Summarize(LoadRun(dir), Options());
  const Counts& train = s.Split("train");
  EXPECT_EQ(train.n, 3);
  EXPECT_EQ(train.grasp, 1);
  EXPECT_EQ(train.reach, 1);
  EXPECT_EQ(train.success, 1);
  EXPECT_EQ(train.errors, 1);
  EXPECT_EQ(s.errors(), 1);
  EXPECT_EQ(s.error_reasons.at("train").at("step_timeout"), 1);
  EXPECT_EQ(s.failure_modes.at("train").at(FailureMode::kError), 1);
  EXPECT_EQ(s.failure_modes.at("train").at(FailureMode::kTimedOut), 1);
  // Timing: 3 x 120 steps in 3 x 2 s; latencies 10, 11, 12 and 30 ms x 3.
  EXPECT_DOUBLE_EQ(s.env_steps_per_s, 60.0);
  EXPECT_DOUBLE_EQ(s.median_latency_ms, (12.0 + 30.0) / 2);
}

TEST(SummarizeTest, RetriedEpisodesCountByTheirLatestAttemptAndAPolicyChangeIsNotStandard) {
  const std::string dir = FreshDir("retried");
  std::vector<nlohmann::json> records = StandardRecords([](auto&&...) { return true; });
  nlohmann::json first = records[5];  // attempt 1 ended in error; attempt 2 succeeded
  first["outcome"] = "error";
  first["reason"] = "connect_failed";
  records[5]["attempt"] = 2;
  records.insert(records.begin(), first);
  nlohmann::json header = Header("retried");
  header["schema_version"] = 2;
  WriteRun(dir, header, records);
  RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_EQ(s.episodes(), 576);
  EXPECT_EQ(s.errors(), 0);
  EXPECT_EQ(s.earlier_attempts, 1);
  EXPECT_TRUE(s.standard()) << (s.deviations.empty() ? "" : s.deviations[0]);

  header["identity"] = {{"kind", "socket"}, {"digest", "sha256:b"}};
  header["identity_changes"] = {{{"date", "d"},
                                 {"from_digest", "sha256:a"},
                                 {"to_digest", "sha256:b"},
                                 {"differences", {"identity.metadata.model: \"a\" vs \"b\""}},
                                 {"episodes_before", 100}}};
  WriteRun(dir, header, records);
  s = Summarize(LoadRun(dir), Options());
  EXPECT_FALSE(s.standard());  // two policies made it: listed, not ranked
  EXPECT_EQ(s.identity_digest, "sha256:b");
  EXPECT_EQ(s.identity_changes, 1);
  ASSERT_EQ(s.deviations.size(), 1u);
  EXPECT_NE(s.deviations[0].find("the policy changed during the run"), std::string::npos);
}

TEST(SummarizeTest, ProvenanceAndPrivilege) {
  const std::string dir = FreshDir("expert");
  WriteRun(dir, Header("expert", 1, /*privileged=*/true), {Record("test", "animal", 0, "success")});
  const RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_TRUE(s.provenance.privileged);
  EXPECT_EQ(s.provenance.Text(), "expert (builtin, backend=test-backend, model=tiny-vla)");
  EXPECT_EQ(s.label, "expert");
}

TEST(SummarizeTest, VerificationStates) {
  const std::string dir = FreshDir("verify");
  WriteRun(dir, Header("verify", 1), {Record("test", "animal", 0, "success")});
  EXPECT_EQ(Summarize(LoadRun(dir), Options()).verification, Verification::kNotReplayed);
  // Evaluated by this build on this host: live, nothing to replay.
  ReportOptions here = Options();
  here.host = "testhost";
  RunSummary live = Summarize(LoadRun(dir), here);
  EXPECT_EQ(live.verification, Verification::kLive);
  EXPECT_EQ(live.verification_text,
            "evaluated live by this build (git abc123) on this host; not replayed");
  here.host = "otherhost";
  EXPECT_EQ(Summarize(LoadRun(dir), here).verification, Verification::kNotReplayed);
  here = Options();
  here.host = "testhost";
  here.git_revision = "fff000";
  EXPECT_EQ(Summarize(LoadRun(dir), here).verification, Verification::kNotReplayed);
  testing::WriteReplay(dir, "verified", 1, "abc123");
  RunSummary s = Summarize(LoadRun(dir), Options());
  EXPECT_EQ(s.verification, Verification::kVerified);
  EXPECT_EQ(s.verification_text, "verified (1 episodes, git abc123)");
  testing::WriteReplay(dir, "verified", 1, "fff000");
  s = Summarize(LoadRun(dir), Options());
  EXPECT_EQ(s.verification, Verification::kStale);
  EXPECT_EQ(s.verification_text,
            "replayed by another build (git fff000, verdict verified; this build is abc123)");
  testing::WriteReplay(dir, "verified", 5, "abc123");
  EXPECT_EQ(Summarize(LoadRun(dir), Options()).verification_text,
            "stale: the replay covered 5 episodes, the run has 1");
  testing::WriteReplay(dir, "mismatch", 1, "abc123");
  s = Summarize(LoadRun(dir), Options());
  EXPECT_EQ(s.verification, Verification::kMismatch);
  EXPECT_EQ(s.verification_text, "replay failed: 0 mismatched, 0 problems (git abc123)");
  testing::WriteReplay(dir, "mismatch", 1, "fff000");  // another build: replay again
  EXPECT_EQ(Summarize(LoadRun(dir), Options()).verification, Verification::kStale);
  std::ofstream(dir + "/replay.json") << "{";
  const RunData broken = LoadRun(dir);
  EXPECT_FALSE(broken.replay.has_value());
  EXPECT_EQ(broken.problems.back(), "replay.json is not valid JSON; treated as not replayed");
}

TEST(SummarizeTest, CategoryOrderFollowsTheCatalogThenAppearance) {
  const std::string dir = FreshDir("order");
  WriteRun(dir, Header("order", 3),
           {Record("test", "zebra", 0, "success", 0), Record("test", "animal", 0, "success", 1),
            Record("test", "number", 0, "success", 2)});
  ReportOptions o = Options();
  o.category_order = {"number", "animal"};
  EXPECT_EQ(Summarize(LoadRun(dir), o).categories,
            (std::vector<std::string>{"number", "animal", "zebra"}));
  EXPECT_EQ(Summarize(LoadRun(dir), Options()).categories,
            (std::vector<std::string>{"zebra", "animal", "number"}));
}

TEST(LoadAndSummarizeTest, UnreadableFolderBecomesAnExcludedSummary) {
  const std::string dir = FreshDir("gone");
  const RunSummary s = LoadAndSummarize(dir, Options());
  EXPECT_FALSE(s.readable());
  EXPECT_EQ(s.name, "gone");
  EXPECT_NE(s.load_error.find("no run.json"), std::string::npos);
}

}  // namespace
}  // namespace wiser::reports
