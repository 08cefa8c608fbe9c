#include "reports/report_formats.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "reports/file_output.h"
#include "tests/reports/run_fixture.h"

namespace wiser::reports {
namespace {

using testing::FreshDir;
using testing::Header;
using testing::Record;
using testing::WriteRun;

ReportOptions Options() {
  ReportOptions o;
  o.catalog_version = "wiser-catalog-1";
  o.git_revision = "abc123";
  return o;
}

// A small run: `successes` of the 12 test tasks of `animal` succeed, and
// train/animal/0 succeeds while train/animal/1 ends in error.
std::string SmallRun(const std::string& name, int successes, bool privileged = false) {
  const std::string dir = FreshDir(name);
  std::vector<nlohmann::json> records = {Record("train", "animal", 0, "success", 0),
                                         Record("train", "animal", 1, "error", 1)};
  for (int i = 0; i < 12; ++i) {
    records.push_back(Record("test", "animal", i, i < successes ? "success" : "failure", 2 + i));
  }
  WriteRun(dir, Header(name, 14, privileged), records);
  return dir;
}

std::vector<RunSummary> Load(const std::vector<std::string>& dirs) {
  std::vector<RunSummary> runs;
  for (const auto& d : dirs) runs.push_back(Summarize(LoadRun(d), Options()));
  return runs;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ReportFormatsTest, SameRunsGiveByteIdenticalFiles) {
  const std::vector<std::string> dirs = {SmallRun("a", 9), SmallRun("b", 4, true)};
  std::vector<std::string> outputs;
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<RunSummary> runs = Load(dirs);
    const std::string out = FreshDir("out" + std::to_string(pass));
    WriteFiles(out, CsvReport(runs));
    WriteFiles(out, TexReport(runs));
    WriteTextFile(out + "/report.json", CanonicalJsonText(ReportJson(runs)));
    WriteTextFile(out + "/report.md", MarkdownReport(runs));
    std::string all;
    for (const char* f : {"runs.csv", "rates.csv", "failure_modes.csv", "episodes.csv", "table.tex",
                          "categories.tex", "report.json", "report.md"}) {
      ASSERT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
      all += std::string(f) + "\n" + ReadAll(out + "/" + f);
    }
    outputs.push_back(all);
  }
  EXPECT_EQ(outputs[0], outputs[1]);
}

TEST(ReportFormatsTest, ReportFilesPicksTheFormatByName) {
  const std::vector<RunSummary> runs = Load({SmallRun("a", 9)});
  using Files = std::map<std::string, std::string>;
  EXPECT_EQ(ReportFiles("markdown", runs), (Files{{"report.md", MarkdownReport(runs)}}));
  EXPECT_EQ(ReportFiles("csv", runs), CsvReport(runs));
  EXPECT_EQ(ReportFiles("json", runs), (Files{{"report.json", CanonicalJsonText(ReportJson(runs))}}));
  EXPECT_EQ(ReportFiles("tex", runs), TexReport(runs));
  try {
    ReportFiles("html", runs);
    FAIL() << "no error for an unknown format";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "report: unknown format 'html'; valid: markdown, csv, json, tex");
  }
}

TEST(ReportFormatsTest, JsonCarriesSchemaContextAndFixedPrecision) {
  const std::vector<RunSummary> runs = Load({SmallRun("a", 9)});
  const nlohmann::json j = ReportJson(runs);
  EXPECT_EQ(j["schema_version"], kReportSchemaVersion);
  const nlohmann::json& run = j["runs"][0];
  EXPECT_EQ(run["context"]["date"], "2025-01-02T03:04:05Z");  // copied, not generated
  EXPECT_EQ(run["config"]["catalog_version"], "wiser-catalog-1");
  EXPECT_EQ(run["results"]["test"]["success"]["k"], 9);
  EXPECT_EQ(run["results"]["test"]["success"]["n"], 12);
  EXPECT_EQ(run["results"]["test"]["success"]["rate"], 0.75);
  EXPECT_EQ(run["results"]["test"]["success"]["wilson95"][0], 0.4677);
  EXPECT_EQ(run["results"]["test"]["success"]["wilson95"][1], 0.9111);
  EXPECT_EQ(run["results"]["train"]["errors"], 1);
  EXPECT_EQ(run["failure_modes"]["test"]["timed_out"], 3);
  EXPECT_EQ(run["error_reasons"]["train"]["step_timeout"], 1);
  // Keys sorted: "categories" precedes "config" precedes "context".
  const std::string text = CanonicalJsonText(j);
  EXPECT_LT(text.find("\"categories\""), text.find("\"config\""));
  EXPECT_LT(text.find("\"config\""), text.find("\"context\""));
}

TEST(ReportFormatsTest, MarkdownShowsIntervalsErrorsAndPrivilege) {
  const std::string md = MarkdownReport(Load({SmallRun("a", 9), SmallRun("x", 1, true)}));
  EXPECT_NE(md.find("| a | socket (openpi-websocket/1, backend=test-backend, model=tiny-vla) | 2 | "
                    "0.50 [0.09, 0.91] | 0.50 [0.09, 0.91] | 0.50 [0.09, 0.91] | 12 | 0.75 "
                    "[0.47, 0.91]"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| x [privileged] |"), std::string::npos);
  EXPECT_NE(md.find("### By cube phrasing"), std::string::npos);
  EXPECT_NE(md.find("| train | step_timeout | 1 |"), std::string::npos);
  EXPECT_NE(md.find("| animal | 2 | 0.50 (1/2) |"), std::string::npos);
}

// Extracts row `label` of table.tex.
std::string TexRow(const std::string& tex, const std::string& label) {
  const size_t at = tex.find("\n" + label + " &");
  if (at == std::string::npos) return "";
  return tex.substr(at + 1, tex.find('\n', at + 1) - at - 1);
}

TEST(ReportFormatsTest, LatexMarksBestBoldAndSecondUnderlined) {
  const std::vector<RunSummary> runs = Load({SmallRun("best", 9), SmallRun("second_a", 6),
                                             SmallRun("second_b", 6), SmallRun("third", 3)});
  const std::string tex = TexReport(runs).at("table.tex");
  EXPECT_NE(tex.find("\\toprule"), std::string::npos);
  EXPECT_NE(tex.find("\\midrule"), std::string::npos);
  EXPECT_NE(tex.find("\\bottomrule"), std::string::npos);
  // Train columns are equal for all runs: all bold, none underlined. Test
  // success 0.75 > 0.50 = 0.50 > 0.25.
  EXPECT_EQ(TexRow(tex, "best"),
            "best & 2 & \\textbf{0.50} & \\textbf{0.50} & \\textbf{0.50} & 12 & \\textbf{0.75} & "
            "\\textbf{0.75} & \\textbf{0.75} \\\\");
  EXPECT_EQ(TexRow(tex, "second\\_a"),
            "second\\_a & 2 & \\textbf{0.50} & \\textbf{0.50} & \\textbf{0.50} & 12 & "
            "\\underline{0.50} & \\underline{0.50} & \\underline{0.50} \\\\");
  EXPECT_EQ(TexRow(tex, "second\\_b"), "second\\_b" + TexRow(tex, "second\\_a").substr(9));
  EXPECT_EQ(TexRow(tex, "third"),
            "third & 2 & \\textbf{0.50} & \\textbf{0.50} & \\textbf{0.50} & 12 & 0.25 & 0.25 & "
            "0.25 \\\\");
}

TEST(ReportFormatsTest, LatexSingleRunHasNoHighlightAndEscapes) {
  const std::string tex = TexReport(Load({SmallRun("a_b", 12, true)})).at("table.tex");
  EXPECT_EQ(TexRow(tex, "a\\_b (privileged)"),
            "a\\_b (privileged) & 2 & 0.50 & 0.50 & 0.50 & 12 & 1.00 & 1.00 & 1.00 \\\\");
  EXPECT_EQ(TexEscape("50% & $x_1 {y} #2 ~ ^ \\"),
            "50\\% \\& \\$x\\_1 \\{y\\} \\#2 \\textasciitilde{} \\textasciicircum{} "
            "\\textbackslash{}");
}

TEST(ReportFormatsTest, CsvIsTidyAndQuoted) {
  const auto files = CsvReport(Load({SmallRun("a", 9)}));
  const std::string& rates = files.at("rates.csv");
  EXPECT_EQ(rates.substr(0, rates.find('\n')),
            "run,label,split,group,value,metric,k,n,rate,wilson_low,wilson_high");
  EXPECT_NE(rates.find("a,a,test,all,,success,9,12,0.7500,0.4677,0.9111\n"), std::string::npos);
  EXPECT_NE(rates.find("a,a,test,category,animal,grasp,9,12,"), std::string::npos);
  const std::string& runs = files.at("runs.csv");
  // The provenance holds commas: quoted.
  EXPECT_NE(runs.find("\"socket (openpi-websocket/1, backend=test-backend, model=tiny-vla)\""),
            std::string::npos);
  const std::string& modes = files.at("failure_modes.csv");
  EXPECT_NE(modes.find("a,a,train,error,step_timeout,1,2\n"), std::string::npos);
  // Errors are counted once, by reason: a split's counts sum to its n.
  EXPECT_EQ(modes.find("a,a,train,error,,"), std::string::npos);
  int train_sum = 0, train_n = 0;
  std::istringstream lines(modes);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("a,a,train,", 0) != 0) continue;
    const size_t n_at = line.rfind(',');
    const size_t count_at = line.rfind(',', n_at - 1);
    train_sum += std::stoi(line.substr(count_at + 1, n_at - count_at - 1));
    train_n = std::stoi(line.substr(n_at + 1));
  }
  EXPECT_EQ(train_n, 2);
  EXPECT_EQ(train_sum, train_n);
}

TEST(ReportFormatsTest, EpisodesCsvHasTheInstructionQuotedAndTheClampedRows) {
  const std::string dir = FreshDir("instructed");
  nlohmann::json quoted = Record("test", "animal", 0, "failure", 0);
  quoted["instruction"] = "put the \"red\" cube, gently, on the cat";
  quoted["clamped"] = {{"rows", 3}, {"entries", {3, 0, 0, 0, 0, 0, 0, 1}}};
  nlohmann::json plain = Record("test", "animal", 1, "failure", 1);
  plain["instruction"] = "put the blue cube on the dog";
  WriteRun(dir, Header("instructed", 2), {quoted, plain});
  const auto files = CsvReport(Load({dir}));
  const std::string& episodes = files.at("episodes.csv");
  EXPECT_EQ(episodes.substr(0, episodes.find('\n')),
            "run,task_id,episode,split,category,index,cube_phrase,picture_phrase,outcome,mode,"
            "reason,grasp,reach,success,instruction,clamped_rows");
  EXPECT_NE(episodes.find(",\"put the \"\"red\"\" cube, gently, on the cat\",3\n"),
            std::string::npos)
      << episodes;
  EXPECT_NE(episodes.find(",put the blue cube on the dog,0\n"), std::string::npos) << episodes;
  const std::string& runs = files.at("runs.csv");
  EXPECT_NE(runs.find(",1,3\n"), std::string::npos) << runs;  // clamped_episodes, clamped_rows
  const std::string markdown = MarkdownReport(Load({dir}));
  EXPECT_NE(markdown.find("- Clamped actions: 1 episode, 3 action rows (joint 1 in 3, gripper in "
                          "1) out of range"),
            std::string::npos)
      << markdown;
}

TEST(ReportFormatsTest, LeaderboardMarkdownKeepsTheReferenceApart) {
  std::vector<RunSummary> runs = Load({SmallRun("a", 9)});
  const std::string md =
      MarkdownLeaderboard(BuildLeaderboard(std::move(runs)), BundledPaperReference());
  EXPECT_NE(md.find("No run follows the standard protocol yet."), std::string::npos);
  EXPECT_NE(md.find("## Not ranked: complete runs off the standard protocol"), std::string::npos);
  const size_t reference = md.find("## Reference: the seed paper's Table 1 (not ranked)");
  ASSERT_NE(reference, std::string::npos);
  EXPECT_NE(md.find("a different simulator from this harness", reference), std::string::npos);
  EXPECT_NE(md.find("| GWM-MPC | GWM-MPC | 20 | 0.97 | 0.95 | 0.92 | 0.99 | 0.88 | 0.87 |"),
            std::string::npos);
}

}  // namespace
}  // namespace wiser::reports
