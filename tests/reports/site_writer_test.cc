#include "reports/site_writer.h"

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/reports/run_fixture.h"

namespace wiser::reports {
namespace {
namespace fs = std::filesystem;

using testing::FreshDir;
using testing::Header;
using testing::StandardRecords;
using testing::WriteRun;

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Leaderboard Board(const std::string& root) {
  ReportOptions o;
  o.catalog_version = "wiser-catalog-1";
  std::vector<RunSummary> runs;
  const std::string expert = root + "/expert run";  // a space: the slug replaces it
  WriteRun(expert, Header("expert", 576, true), StandardRecords([](auto&&...) { return true; }));
  // Media for one episode: the page must link exactly these.
  fs::create_directories(expert + "/frames");
  fs::create_directories(expert + "/videos");
  std::ofstream(expert + "/frames/test_animal_04_ep0_first.jpg") << "jpg";
  std::ofstream(expert + "/frames/test_animal_04_ep0_last.jpg") << "jpg";
  std::ofstream(expert + "/videos/test_animal_04_ep0.mp4") << "mp4";
  runs.push_back(Summarize(LoadRun(expert), o));
  const std::string vla = root + "/vla";
  WriteRun(vla, Header("vla <b>"), StandardRecords([](const std::string& split, int c, int i) {
             return split == "train" || (c + i) % 3 == 0;
           }));
  runs.push_back(Summarize(LoadRun(vla), o));
  runs.push_back(LoadAndSummarize(root + "/missing", o));
  return BuildLeaderboard(std::move(runs));
}

// Every href and src of the pages under `site` must name an existing file.
std::vector<std::string> BrokenLinks(const fs::path& site) {
  std::vector<std::string> broken;
  const std::regex link(R"((?:href|src)="([^"#]+)(#[^"]*)?")");
  for (const auto& entry : fs::recursive_directory_iterator(site)) {
    if (entry.path().extension() != ".html") continue;
    const std::string html = ReadAll(entry.path());
    for (auto it = std::sregex_iterator(html.begin(), html.end(), link);
         it != std::sregex_iterator(); ++it) {
      const std::string target = (*it)[1];
      if (!fs::exists(entry.path().parent_path() / target)) {
        broken.push_back(entry.path().string() + " -> " + target);
      }
    }
  }
  return broken;
}

TEST(SiteWriterTest, WritesPagesWhoseLinksResolve) {
  const std::string root = FreshDir("runs");
  const Leaderboard board = Board(root);
  SiteOptions options;
  options.out_dir = FreshDir("site");
  WriteSite(board, BundledPaperReference(), options);
  const fs::path site(options.out_dir);
  for (const char* f : {"index.html", "protocol.html", "style.css", "sort.js", "leaderboard.json",
                        "runs/expert_run/index.html", "runs/vla/index.html",
                        "runs/expert_run/frames/test_animal_04_ep0_first.jpg",
                        "runs/expert_run/videos/test_animal_04_ep0.mp4"}) {
    EXPECT_TRUE(fs::exists(site / f)) << f;
  }
  EXPECT_EQ(BrokenLinks(site), std::vector<std::string>{});

  const std::string index = ReadAll(site / "index.html");
  EXPECT_NE(index.find("vla &lt;b&gt;"), std::string::npos);  // labels are escaped
  EXPECT_EQ(index.find("vla <b>"), std::string::npos);
  EXPECT_NE(index.find("class=\"badge privileged\""), std::string::npos);
  EXPECT_NE(index.find("Reference: numbers reported in the seed paper"), std::string::npos);
  EXPECT_NE(index.find("/missing&#39;: no such folder"), std::string::npos);  // shown, unranked
  // No network: nothing refers to another host.
  for (const auto& entry : fs::recursive_directory_iterator(site)) {
    if (entry.path().extension() != ".html" && entry.path().extension() != ".css") continue;
    const std::string text = ReadAll(entry.path());
    EXPECT_EQ(text.find("src=\"http"), std::string::npos) << entry.path();
    EXPECT_EQ(text.find("href=\"http"), std::string::npos) << entry.path();
    EXPECT_EQ(text.find("@import"), std::string::npos) << entry.path();
    EXPECT_EQ(text.find("url("), std::string::npos) << entry.path();
  }

  const std::string page = ReadAll(site / "runs/expert_run/index.html");
  EXPECT_NE(page.find("<svg"), std::string::npos);
  EXPECT_NE(page.find("href=\"frames/test_animal_04_ep0_first.jpg\""), std::string::npos);
  EXPECT_NE(page.find("href=\"videos/test_animal_04_ep0.mp4\""), std::string::npos);
  EXPECT_EQ(page.find("test_animal_05_ep0_first.jpg"), std::string::npos);  // absent: no link
  EXPECT_NE(page.find("id=\"grid-train\""), std::string::npos);
  EXPECT_NE(page.find("id=\"grid-test\""), std::string::npos);
}

// One category of the test split with an error: listed unranked with its
// errors, and its chart still shows the whole legend.
TEST(SiteWriterTest, UnrankedRunShowsErrorsAndAOneCategoryChartKeepsItsLegend) {
  const std::string root = FreshDir("runs");
  const std::string dir = root + "/subset";
  nlohmann::json header = Header("subset", 12);
  header["config"]["selection"]["split"] = "test";
  header["context"]["policy"]["metadata"]["checkpoint"] =
      "a-very-long-checkpoint-name-that-would-widen-the-table-a-lot";
  std::vector<nlohmann::json> records;
  for (int i = 0; i < 12; ++i) {
    records.push_back(testing::Record("test", "animal", i, i == 3 ? "error" : "success", i));
  }
  WriteRun(dir, header, records);
  ReportOptions o;
  o.catalog_version = "wiser-catalog-1";
  std::vector<RunSummary> runs = {Summarize(LoadRun(dir), o)};
  ASSERT_FALSE(runs[0].standard());
  SiteOptions options;
  options.out_dir = FreshDir("site");
  WriteSite(BuildLeaderboard(std::move(runs)), BundledPaperReference(), options);
  const std::string index = ReadAll(fs::path(options.out_dir) / "index.html");
  const size_t unranked = index.find("<section id=\"unranked\">");
  ASSERT_NE(unranked, std::string::npos);
  const std::string section = index.substr(unranked, index.find("</section>", unranked) - unranked);
  EXPECT_NE(section.find("<th class=\"num\">Errors</th>"), std::string::npos) << section;
  EXPECT_NE(section.find("<td class=\"num\" data-v=\"1.0000\">1</td></tr>"), std::string::npos)
      << section;
  // The Policy cell: the short form, the whole provenance in the tooltip.
  const std::smatch cell = [&] {
    std::smatch m;
    std::regex_search(section, m,
                      std::regex("<td class=\"policy\" title=\"([^\"]*)\">([^<]*)</td>"));
    return m;
  }();
  ASSERT_FALSE(cell.empty()) << section;
  EXPECT_LE(cell[2].str().size(), kShortTextChars);
  EXPECT_NE(cell[1].str().find("a-very-long-checkpoint-name-that-would-widen-the-table-a-lot"),
            std::string::npos);
  // The chart of one category is as wide as its legend (which ends near x = 150).
  const std::string page = ReadAll(fs::path(options.out_dir) / "runs/subset/index.html");
  std::smatch width;
  ASSERT_TRUE(std::regex_search(page, width, std::regex("<svg [^>]*width=\"(\\d+)\"")));
  EXPECT_GE(std::stoi(width[1]), 168);
}

TEST(SiteWriterTest, SameRunsGiveTheSameBytes) {
  const std::string root = FreshDir("runs");
  std::vector<std::string> texts;
  for (int pass = 0; pass < 2; ++pass) {
    SiteOptions options;
    options.out_dir = FreshDir("site" + std::to_string(pass));
    WriteSite(Board(root), BundledPaperReference(), options);
    std::string all;
    for (const char* f :
         {"index.html", "leaderboard.json", "runs/expert_run/index.html", "runs/vla/index.html"}) {
      all += ReadAll(fs::path(options.out_dir) / f);
    }
    texts.push_back(all);
  }
  EXPECT_EQ(texts[0], texts[1]);
}

TEST(SiteWriterTest, SlugsAreSafeFolderNames) {
  EXPECT_EQ(RunSlug("expert run/1"), "expert_run_1");
  EXPECT_EQ(RunSlug(".."), "run..");
  EXPECT_EQ(RunSlug(""), "run");
  EXPECT_EQ(HtmlEscape("<a href=\"x\">&'"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;");
}

}  // namespace
}  // namespace wiser::reports
