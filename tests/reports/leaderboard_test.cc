#include "reports/leaderboard.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "reports/report_formats.h"
#include "reports/site_writer.h"
#include "tests/reports/run_fixture.h"

namespace wiser::reports {
namespace {

using testing::FreshDir;
using testing::Header;
using testing::StandardRecords;
using testing::WriteRun;

ReportOptions Options() {
  ReportOptions o;
  o.catalog_version = "wiser-catalog-1";
  return o;
}

// A standard run whose first `train` tasks of every train scene and first
// `test` tasks of every test scene succeed.
RunSummary StandardRun(const std::string& name, int train, int test) {
  const std::string dir = FreshDir(name);
  WriteRun(dir, Header(name), StandardRecords([&](const std::string& split, int, int index) {
             return index < (split == "train" ? train : test);
           }));
  return Summarize(LoadRun(dir), Options());
}

TEST(LeaderboardTest, RanksByTestThenTrainSuccessAndSharesTiedRanks) {
  std::vector<RunSummary> runs;
  runs.push_back(StandardRun("low", 12, 2));
  runs.push_back(StandardRun("high", 6, 9));
  runs.push_back(StandardRun("tie_a", 10, 5));
  runs.push_back(StandardRun("tie_b", 10, 5));
  runs.push_back(StandardRun("better_train", 11, 5));
  const Leaderboard board = BuildLeaderboard(std::move(runs));
  ASSERT_EQ(board.ranked.size(), 5u);
  std::vector<std::string> order;
  std::vector<int> ranks;
  for (const auto& r : board.ranked) {
    order.push_back(r.summary.name);
    ranks.push_back(r.rank);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"high", "better_train", "tie_a", "tie_b", "low"}));
  EXPECT_EQ(ranks, (std::vector<int>{1, 2, 3, 3, 5}));
  EXPECT_TRUE(board.unranked.empty());
  EXPECT_TRUE(board.excluded.empty());
}

TEST(LeaderboardTest, NonStandardIncompleteAndUnreadableRunsStayOut) {
  std::vector<RunSummary> runs;
  runs.push_back(StandardRun("standard", 12, 12));

  const std::string subset = FreshDir("subset");
  nlohmann::json header = Header("subset", 1);
  header["config"]["selection"]["split"] = "test";
  WriteRun(subset, header, {testing::Record("test", "animal", 0, "success")});
  runs.push_back(Summarize(LoadRun(subset), Options()));

  const std::string partial = FreshDir("partial");
  WriteRun(partial, Header("partial"), {testing::Record("test", "animal", 0, "success")});
  runs.push_back(Summarize(LoadRun(partial), Options()));

  runs.push_back(LoadAndSummarize(FreshDir("not_a_run"), Options()));

  const Leaderboard board = BuildLeaderboard(std::move(runs));
  ASSERT_EQ(board.ranked.size(), 1u);
  EXPECT_EQ(board.ranked[0].summary.name, "standard");
  ASSERT_EQ(board.unranked.size(), 1u);
  EXPECT_EQ(board.unranked[0].name, "subset");
  ASSERT_EQ(board.excluded.size(), 2u);
  EXPECT_EQ(board.excluded[0].name, "partial");
  EXPECT_EQ(board.excluded[1].name, "not_a_run");
  EXPECT_EQ(board.AllReadable().size(), 3u);  // the unreadable folder has no page
}

// A standard run whose policy metadata says compares_with `group`; live when
// `live` (this build's revision and host), else delivered as logs and not replayed.
RunSummary Counterpart(const std::string& name, const std::string& group, bool live) {
  const std::string dir = FreshDir(name);
  nlohmann::json header = Header(name);
  header["context"]["policy"]["metadata"]["compares_with"] = group;
  WriteRun(dir, header, StandardRecords([](const std::string& split, int, int index) {
             return split == "train" ? index < 11 : index < 2;
           }));
  ReportOptions o = Options();
  if (live) {
    o.git_revision = "abc123";
    o.host = "testhost";
  }
  return Summarize(LoadRun(dir), o);
}

TEST(LeaderboardTest, RunsBesideTheReferenceAreVerifiedOrLiveAndNameAPaperGroup) {
  std::vector<RunSummary> runs;
  runs.push_back(StandardRun("plain", 12, 3));
  runs.push_back(Counterpart("learned", "VLA", true));
  runs.push_back(Counterpart("unknown_group", "Robot", true));
  runs.push_back(Counterpart("not_replayed", "VLA", false));
  EXPECT_EQ(runs[1].provenance.compares_with, "VLA");
  EXPECT_EQ(runs[1].verification, Verification::kLive);
  EXPECT_EQ(runs[3].verification, Verification::kNotReplayed);
  const Leaderboard board = BuildLeaderboard(std::move(runs));
  const PaperReference& reference = BundledPaperReference();
  const auto beside = RunsBesideReference(board, reference);
  ASSERT_EQ(beside.size(), 1u);
  EXPECT_EQ(beside[0]->summary.name, "learned");

  const std::string md = MarkdownLeaderboard(board, reference);
  const size_t table = md.find("### Run here, beside the paper's rows");
  ASSERT_NE(table, std::string::npos);
  EXPECT_GT(table, md.find("## Reference: the seed paper's Table 1"));
  EXPECT_NE(md.find("| VLA |", table), std::string::npos);
  EXPECT_EQ(md.find("not_replayed", table), std::string::npos);
  const nlohmann::json json = LeaderboardJson(board, reference);
  EXPECT_EQ(json["beside_reference"],
            nlohmann::json::parse(R"([{"name": "learned", "compares_with": "VLA"}])"));
  SiteOptions site;
  site.out_dir = FreshDir("site");
  WriteSite(board, reference, site);
  std::ifstream in(std::filesystem::path(site.out_dir) / "index.html");
  std::ostringstream html;
  html << in.rdbuf();
  const size_t section = html.str().find("id=\"beside-reference\"");
  ASSERT_NE(section, std::string::npos);
  EXPECT_GT(section, html.str().find("id=\"reference\""));
  EXPECT_NE(html.str().find("<tr class=\"beside-run\">", section), std::string::npos);
  EXPECT_EQ(html.str().find("not_replayed", section), std::string::npos);
  // Without such a run there is no table.
  std::vector<RunSummary> plain;
  plain.push_back(StandardRun("plain", 12, 3));
  EXPECT_EQ(MarkdownLeaderboard(BuildLeaderboard(std::move(plain)), reference)
                .find("beside the paper's rows"),
            std::string::npos);
}

TEST(LeaderboardTest, AScorerTrainedHereIsNamedBesideThePapersRows) {
  const std::string dir = FreshDir("gt_mpc_mini");
  nlohmann::json header = Header("gt_mpc_mini");
  header["context"]["policy"]["parameters"] = {
      {"compares_with", "GWM ablation"},
      {"backend",
       {{"backend", "mini"}, {"model", "wiser-mini"}, {"trained_here", true},
        {"weights_sha256", "sha256:0123456789abcdef0123456789abcdef"},
        {"zero_shot", {{"colours_in_scene_of_4", 1.0}, {"pictures_literal_in_scene_of_3", 0.8123}}}}}};
  WriteRun(dir, header, StandardRecords([](const std::string& split, int, int index) {
             return split == "train" ? index < 11 : index < 2;
           }));
  ReportOptions o = Options();
  o.git_revision = "abc123";
  o.host = "testhost";
  std::vector<RunSummary> runs;
  runs.push_back(Summarize(LoadRun(dir), o));
  EXPECT_EQ(runs[0].provenance.scorer,
            "wiser-mini (weights sha256:0123456789abcdef...; zero-shot on the catalog: "
            "colours_in_scene_of_4=1, pictures_literal_in_scene_of_3=0.81)");
  const Leaderboard board = BuildLeaderboard(std::move(runs));
  const std::string md = MarkdownLeaderboard(board, BundledPaperReference());
  EXPECT_NE(md.find("Scorers trained here"), std::string::npos);
  EXPECT_NE(md.find("pictures_literal_in_scene_of_3=0.81"), std::string::npos);
  SiteOptions site;
  site.out_dir = FreshDir("site_scorer");
  WriteSite(board, BundledPaperReference(), site);
  std::ifstream in(std::filesystem::path(site.out_dir) / "index.html");
  std::ostringstream html;
  html << in.rdbuf();
  EXPECT_NE(html.str().find("<ul class=\"scorers\">"), std::string::npos);
}

TEST(PaperReferenceTest, BundledTableIsThePapersTableOne) {
  const PaperReference& ref = BundledPaperReference();
  EXPECT_EQ(ref.title, "Grounded World Model for Semantically Generalizable Planning");
  EXPECT_NE(ref.simulator.find("ManiSkill"), std::string::npos);
  ASSERT_EQ(ref.rows.size(), 18u);  // 10 VLAs, their average, GWM-MPC, 6 ablations
  const ReferenceRow& instruct = ref.rows[0];
  EXPECT_EQ(instruct.method, "InstructVLA");
  EXPECT_EQ(*instruct.gpu_hours, 70);
  EXPECT_EQ(instruct.train[2], 0.89);
  EXPECT_EQ(instruct.test[0], 0.79);
  int vlas = 0;
  for (const auto& row : ref.rows) {
    if (row.group == "VLA" && !row.average) ++vlas;
    if (row.method == "GWM-MPC") {
      EXPECT_EQ(row.test[2], 0.87);
      EXPECT_EQ(row.train[2], 0.92);
    }
    if (row.method == "GT-MPC") {
      EXPECT_FALSE(row.gpu_hours.has_value());
    }
  }
  EXPECT_EQ(vlas, 10);
}

TEST(PaperReferenceTest, BadTablesAreNamed) {
  const auto error = [](const nlohmann::json& j) {
    try {
      ParsePaperReference(j, "ref.json");
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(error(nlohmann::json::object()), "ref.json: no 'source'");
  nlohmann::json j = {{"source",
                       {{"title", "t"},
                        {"authors", "a"},
                        {"table", "1"},
                        {"code", "c"},
                        {"simulator", "s"},
                        {"note", "n"}}},
                      {"rows",
                       {{{"method", "m"},
                         {"group", "g"},
                         {"train", {{"grasp", 1.5}, {"reach", 0}, {"success", 0}}},
                         {"test", {{"grasp", 0}, {"reach", 0}, {"success", 0}}}}}}};
  EXPECT_EQ(error(j), "ref.json rows[0] train: rate 1.500000 is outside [0, 1]");
}

}  // namespace
}  // namespace wiser::reports
