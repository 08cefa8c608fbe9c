// The run-folder library: the typed record and header against the files the
// previous schema wrote (the logged baselines), the reader's torn lines,
// duplicates and attempts, the writer's resume rules, and the one Counts.
#include "runs/run_folder.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/file_io.h"
#include "runs/counts.h"
#include "runs/json_fields.h"

namespace wiser::runs {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(::testing::TempDir()) / "wiser_runs" /
                       (std::string(info->test_suite_name()) + "." + info->name()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string Baseline(const std::string& file) {
  return std::string(WISER_SOURCE_DIR) + "/baselines/random-skill/" + file;
}

// A small valid record of `task` ("test/animal/4").
EpisodeRecord Record(const std::string& split, int index, Outcome outcome, int attempt = 1) {
  EpisodeRecord r;
  r.split = split;
  r.category = "animal";
  r.index = index;
  r.task_id = split + "/animal/" + std::to_string(index);
  r.attempt = attempt;
  r.outcome = outcome;
  r.metrics.success = outcome == Outcome::kSuccess;
  r.metrics.grasp = r.metrics.reach = outcome != Outcome::kFailure;  // errors keep partial metrics
  if (outcome == Outcome::kError) r.reason = "bad_shape";
  return r;
}

void WriteLines(const std::string& path, const std::vector<EpisodeRecord>& records,
                const std::string& tail = "") {
  std::ofstream out(path);
  for (const auto& r : records) out << CanonicalJson(r.ToJson()) << "\n";
  out << tail;
}

RunHeader Header() {
  RunHeader h;
  h.config.policy = "socket";
  h.config.label = "test";
  h.context.planned_episodes = 2;
  return h;
}

TEST(EpisodeRecordTest, ASchemaOneBaselineRecordRoundTripsByteForByte) {
  std::ifstream in(Baseline("episodes.jsonl"));
  std::string line;
  int lines = 0;
  while (std::getline(in, line) && lines < 50) {
    ++lines;
    nlohmann::json json = nlohmann::json::parse(line);
    const EpisodeRecord r = EpisodeRecord::FromJson(json, "baseline");
    nlohmann::json again = r.ToJson();
    EXPECT_EQ(again["attempt"], 1);  // schema 1 had no attempts
    again.erase("attempt");
    EXPECT_EQ(CanonicalJson(again), CanonicalJson(json)) << r.task_id;
  }
  EXPECT_EQ(lines, 50);
}

TEST(EpisodeRecordTest, InvalidFieldsAreNamed) {
  nlohmann::json j = Record("test", 4, Outcome::kSuccess).ToJson();
  j["task_id"] = "test/animal/5";
  EXPECT_THROW(
      {
        try {
          EpisodeRecord::FromJson(j, "here");
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(),
                       "here: task_id 'test/animal/5' disagrees with split/category/index "
                       "('test/animal/4')");
          throw;
        }
      },
      std::runtime_error);
  j = Record("test", 4, Outcome::kSuccess).ToJson();
  j["actions"] = {{1, 2, 3}};
  try {
    EpisodeRecord::FromJson(j, "here");
    FAIL() << "a short action was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "here: action 0 must hold 8 numbers");
  }
  j = Record("test", 4, Outcome::kSuccess).ToJson();
  j["index"] = "four";
  try {
    EpisodeRecord::FromJson(j, "here");
    FAIL() << "a string index was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "here: 'index' has the wrong type: \"four\"");
  }
}

TEST(EpisodeRecordTest, UnknownKeysAreKept) {
  nlohmann::json j = Record("train", 0, Outcome::kFailure).ToJson();
  j["from_a_newer_wiser"] = {{"x", 1}};
  j["metrics"]["new_metric"] = 0.5;
  EXPECT_EQ(EpisodeRecord::FromJson(j, "here").ToJson(), j);
}

TEST(EpisodeRecordTest, ClampCountsRoundTripAndAreAbsentWhenNothingWasClamped) {
  EpisodeRecord r = Record("test", 4, Outcome::kFailure);
  EXPECT_FALSE(r.ToJson().contains("clamped"));
  EXPECT_FALSE(EpisodeRecord::FromJson(r.ToJson(), "here").clamped);
  r.clamped = ClampCounts{5, {5, 0, 0, 0, 0, 0, 2, 1}};
  const nlohmann::json j = r.ToJson();
  EXPECT_EQ(j["clamped"], nlohmann::json::parse(R"({"entries":[5,0,0,0,0,0,2,1],"rows":5})"));
  const EpisodeRecord again = EpisodeRecord::FromJson(j, "here");
  ASSERT_TRUE(again.clamped);
  EXPECT_EQ(again.clamped->rows, 5);
  EXPECT_EQ(again.clamped->entries[6], 2);
  EXPECT_EQ(CanonicalJson(again.ToJson()), CanonicalJson(j));
  nlohmann::json short_entries = j;
  short_entries["clamped"]["entries"] = {1, 2};
  EXPECT_THAT([&] { EpisodeRecord::FromJson(short_entries, "here"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  ::testing::StrEq("here: clamped.entries has 2 numbers; valid: 8")));
}

TEST(CountsTest, ClampTotalsAddUpTheRecordsAndSayWhichEntries) {
  std::vector<EpisodeRecord> records = {Record("test", 0, Outcome::kFailure),
                                        Record("test", 1, Outcome::kFailure),
                                        Record("test", 2, Outcome::kFailure)};
  EXPECT_EQ(CountClamped(records).Text(), "");
  records[0].clamped = ClampCounts{3, {3, 0, 0, 0, 0, 0, 0, 1}};
  records[2].clamped = ClampCounts{1, {0, 1, 0, 0, 0, 0, 0, 0}};
  const ClampTotals t = CountClamped(records);
  EXPECT_EQ(t.episodes, 2);
  EXPECT_EQ(t.rows, 4);
  EXPECT_EQ(t.Text(), "2 episodes, 4 action rows (joint 1 in 3, joint 2 in 1, gripper in 1)");
}

TEST(EpisodeRecordTest, ModeActionsRoundTripAndMustMatchTheActions) {
  EpisodeRecord r = Record("test", 4, Outcome::kFailure);
  EXPECT_FALSE(r.ToJson().contains("mode_actions"));
  r.actions = {{0, 1, 2, 3, 4, 5, 6, 1}, {0, 1, 2, 3, 4, 5, 6, -1}};
  r.mode_actions = {{0.5, 0, 0, 0, 0, 0, 1}, {0, -0.25, 0, 0, 0, 0, -1}};
  r.ik_failures = 1;
  const nlohmann::json j = r.ToJson();
  const EpisodeRecord again = EpisodeRecord::FromJson(j, "here");
  EXPECT_EQ(again.mode_actions, r.mode_actions);
  EXPECT_EQ(again.ik_failures, 1);
  EXPECT_EQ(CanonicalJson(again.ToJson()), CanonicalJson(j));
  nlohmann::json short_rows = j;
  short_rows["mode_actions"].erase(1);
  EXPECT_THAT([&] { EpisodeRecord::FromJson(short_rows, "here"); },
              ::testing::ThrowsMessage<std::runtime_error>(
                  HasSubstr("'mode_actions' must be a list of one row per action (2)")));
  nlohmann::json ragged = j;
  ragged["mode_actions"][1] = {1, 2};
  EXPECT_THAT([&] { EpisodeRecord::FromJson(ragged, "here"); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("mode action 1 must hold")));
}

TEST(RunHeaderTest, TheControlModeIsRecordedAndDefaultsToJointPositions) {
  RunHeader h = Header();
  EXPECT_EQ(h.ControlMode(), "pd_joint_pos");
  EXPECT_FALSE(h.ToJson()["context"].contains("control_mode"));
  EXPECT_FALSE(h.ToJson()["config"].contains("control_mode_flag"));
  h.context.control_mode = "pd_ee_delta_pose";
  h.config.control_mode_flag = "pd_ee_delta_pose";
  const RunHeader again = RunHeader::FromJson(h.ToJson(), "here");
  EXPECT_EQ(again.ControlMode(), "pd_ee_delta_pose");
  EXPECT_EQ(again.config.control_mode_flag, "pd_ee_delta_pose");
}

TEST(CountsTest, ClampTextNamesAModesEntries) {
  std::vector<EpisodeRecord> records = {Record("test", 0, Outcome::kFailure)};
  records[0].clamped = ClampCounts{2, {2, 0, 0, 0, 0, 0, 1, 0}};
  EXPECT_EQ(CountClamped(records).Text(7), "1 episode, 2 action rows (entry 1 in 2, gripper in 1)");
}

TEST(EpisodeRecordTest, StemAndKey) {
  const EpisodeRecord r = Record("test", 4, Outcome::kSuccess);
  EXPECT_EQ(r.Stem(), "test_animal_04_ep0");
  EXPECT_EQ(r.Key(), "test/animal/4#0");
}

// A Panda run's header says nothing of the robot (runs made before it read
// back as they were); another robot is written, and so is the URDF digest.
TEST(RunHeaderTest, TheRobotIsWrittenUnlessItIsThePanda) {
  RunConfig panda;
  EXPECT_FALSE(panda.ToJson().contains("robot"));
  EXPECT_EQ(RunConfig::FromJson(panda.ToJson(), "panda").robot, "panda");
  RunConfig xarm6;
  xarm6.robot = "xarm6";
  EXPECT_EQ(xarm6.ToJson()["robot"], "xarm6");
  EXPECT_EQ(RunConfig::FromJson(xarm6.ToJson(), "xarm6").robot, "xarm6");
  EXPECT_FALSE(JsonDifferences(panda.ToJson(), xarm6.ToJson(), "config").empty());
  RunContext context;
  EXPECT_FALSE(context.ToJson().contains("robot_urdf_sha256"));
  context.robot_urdf_sha256 = "sha256:00";
  EXPECT_EQ(RunContext::FromJson(context.ToJson(), "context").robot_urdf_sha256, "sha256:00");
}

TEST(RunHeaderTest, ASchemaOneBaselineHeaderRoundTrips) {
  const nlohmann::json json = nlohmann::json::parse(common::ReadFile(Baseline("run.json")));
  const RunHeader h = RunHeader::FromJson(json, "baseline");
  EXPECT_EQ(h.schema_version, 1);
  EXPECT_EQ(h.config.ToJson(), json["config"]);
  EXPECT_EQ(h.context.ToJson(), json["context"]);
  EXPECT_EQ(h.context.planned_episodes, 576);
  EXPECT_FALSE(h.identity.has_value());
  nlohmann::json operational = h.operational.ToJson();
  EXPECT_EQ(operational["retry_errors"], true);  // defaults for what schema 1 lacked
  operational.erase("retry_errors");
  operational.erase("fail_fast");
  EXPECT_EQ(operational, json["operational"]);
}

TEST(RunHeaderTest, OtherSchemaVersionsAreRefused) {
  nlohmann::json json = Header().ToJson();
  json["schema_version"] = 3;
  try {
    RunHeader::FromJson(json, "run 'x'");
    FAIL() << "schema 3 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "run 'x': run.json schema_version 3 is not supported; this wiser reads versions "
                 "1 to 2");
  }
}

TEST(RunHeaderTest, IdentityDigestCoversEveryField) {
  PolicyIdentity a;
  a.kind = "socket";
  a.metadata = {{"policy", "A"}};
  a.Seal();
  EXPECT_THAT(a.digest, ::testing::StartsWith("sha256:"));
  EXPECT_EQ(a.digest.size(), 7u + 64u);
  PolicyIdentity b = a;
  b.metadata["policy"] = "B";
  b.Seal();
  EXPECT_NE(a.digest, b.digest);
  PolicyIdentity again = PolicyIdentity::FromJson(a.ToJson(), "x");
  again.Seal();
  EXPECT_EQ(again.digest, a.digest);
}

TEST(RunFolderTest, TornTailAndDuplicatesAreProblemsAndTheFirstIsKept) {
  const std::string dir = FreshDir("torn");
  common::WriteFileAtomically(HeaderPath(dir), PrettyJson(Header().ToJson()));
  WriteLines(EpisodesPath(dir),
             {Record("test", 0, Outcome::kSuccess), Record("test", 0, Outcome::kFailure)},
             "{\"task_id\": \"test/anim");
  const RunFolder run = ReadRunFolder(dir);
  ASSERT_EQ(run.records.size(), 1u);
  EXPECT_EQ(run.records[0].outcome, Outcome::kSuccess);
  ASSERT_EQ(run.problems.size(), 2u);
  EXPECT_EQ(run.problems[0],
            "episodes.jsonl line 2 repeats episode test/animal/0#0; the first record is kept");
  EXPECT_EQ(run.problems[1], "episodes.jsonl line 3 is torn (no newline); dropped");
}

TEST(RunFolderTest, TheHighestAttemptIsTheResultAndEarlierOnesAreKept) {
  const std::string dir = FreshDir("attempts");
  common::WriteFileAtomically(HeaderPath(dir), PrettyJson(Header().ToJson()));
  WriteLines(EpisodesPath(dir),
             {Record("test", 0, Outcome::kError, 1), Record("test", 1, Outcome::kSuccess, 1),
              Record("test", 0, Outcome::kError, 2), Record("test", 0, Outcome::kSuccess, 3)});
  const RunFolder run = ReadRunFolder(dir);
  ASSERT_EQ(run.records.size(), 2u);
  EXPECT_EQ(run.records[0].task_id, "test/animal/1");
  EXPECT_EQ(run.records[1].task_id, "test/animal/0");
  EXPECT_EQ(run.records[1].attempt, 3);
  EXPECT_EQ(run.records[1].outcome, Outcome::kSuccess);
  ASSERT_EQ(run.earlier_attempts.size(), 2u);
  EXPECT_EQ(run.earlier_attempts[0].attempt, 1);
  EXPECT_EQ(run.earlier_attempts[1].attempt, 2);
  EXPECT_TRUE(run.problems.empty());
  EXPECT_EQ(run.errors(), 0);
}

TEST(RunFolderTest, ACompleteLineThatIsNotJsonIsAnErrorNotADrop) {
  const std::string dir = FreshDir("garbage");
  common::WriteFileAtomically(HeaderPath(dir), PrettyJson(Header().ToJson()));
  WriteLines(EpisodesPath(dir), {Record("test", 0, Outcome::kSuccess)}, "garbage\n");
  try {
    ReadRunFolder(dir);
    FAIL() << "a damaged line was dropped silently";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("run '" + dir + "': episodes.jsonl line 2 is not JSON"));
  }
}

TEST(RunWriterTest, ResumeCutsATornTailKeepsTheContextAndRefusesAnotherConfig) {
  const std::string dir = FreshDir("resume");
  {
    RunHeader h = Header();
    h.context.date = "first";
    RunWriter writer(dir, h);
    EXPECT_FALSE(writer.resumed());
    writer.Append(Record("test", 0, Outcome::kSuccess));
  }
  std::ofstream(EpisodesPath(dir), std::ios::app) << "{\"torn";
  RunHeader second = Header();
  second.context.date = "second";
  RunWriter writer(dir, second);
  EXPECT_TRUE(writer.resumed());
  EXPECT_EQ(writer.existing().records.size(), 1u);
  EXPECT_EQ(writer.header().context.date, "first");
  writer.Append(Record("test", 1, Outcome::kSuccess));
  const RunFolder run = ReadRunFolder(dir);
  EXPECT_EQ(run.records.size(), 2u);
  EXPECT_TRUE(run.problems.empty());

  RunHeader other = Header();
  other.config.rounds = 2;
  try {
    RunWriter refused(dir, other);
    FAIL() << "another config was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("holds a run with a different config"));
    EXPECT_THAT(e.what(), HasSubstr("config.rounds: 1 vs 2"));
  }
}

TEST(RunWriterTest, ASchemaOneFolderIsUpgradedWhenResumed) {
  const std::string dir = FreshDir("upgrade");
  fs::copy_file(Baseline("run.json"), HeaderPath(dir));
  std::ifstream in(Baseline("episodes.jsonl"));
  std::string line;
  std::getline(in, line);
  std::ofstream(EpisodesPath(dir)) << line << "\n";
  RunHeader h = ReadRunFolder(dir).header;
  h.context = RunContext{};
  RunWriter writer(dir, h);
  const RunFolder run = ReadRunFolder(dir);
  EXPECT_EQ(run.header.schema_version, kRunSchemaVersion);
  EXPECT_EQ(run.header.context.upgraded_from_schema_version, 1);
  EXPECT_EQ(run.header.context.host, "vm");  // the first session's context is kept
  EXPECT_EQ(run.records.size(), 1u);
}

TEST(CountsTest, ErrorsCountAsFailuresWhateverTheirPartialMetrics) {
  std::vector<EpisodeRecord> records = {Record("test", 0, Outcome::kSuccess),
                                        Record("test", 1, Outcome::kError),
                                        Record("test", 2, Outcome::kFailure)};
  const auto by_split = CountBySplit(records);
  const Counts& c = by_split.at("test");
  EXPECT_EQ(c.n, 3);
  EXPECT_EQ(c.grasp, 1);  // the error's grasp does not count
  EXPECT_EQ(c.reach, 1);
  EXPECT_EQ(c.success, 1);
  EXPECT_EQ(c.errors, 1);
  EXPECT_EQ(SplitTable(by_split, false),
            "| split | episodes |       grasp |       reach |     success | errors |\n"
            "|:------|---------:|------------:|------------:|------------:|-------:|\n"
            "| test  |        3 | 0.333 (1/3) | 0.333 (1/3) | 0.333 (1/3) |      1 |\n");
}

}  // namespace
}  // namespace wiser::runs
