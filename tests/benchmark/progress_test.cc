#include "benchmark/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

namespace wiser::benchmark {
namespace {

// Everything a Progress wrote into a temporary FILE*.
std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) out.append(buffer, n);
  return out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = 0;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') {
      lines.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  if (start < text.size()) lines.push_back(text.substr(start));
  return lines;
}

TEST(ProgressTest, LogPrintsAboutOneLinePerTenthAndNoCarriageReturns) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress progress("eval", 576, 0, f, /*interactive=*/0);
    for (size_t done = 1; done <= 576; ++done) {
      progress.Update(done, std::to_string(done) + " success, 0 errors");
    }
    progress.Finish();
  }
  const std::string text = Contents(f);
  std::fclose(f);
  EXPECT_EQ(text.find('\r'), std::string::npos);
  const auto lines = Lines(text);
  // A line each 57 episodes (a tenth), the last at 576/576, and no repeat at Finish.
  ASSERT_GE(lines.size(), 10u);
  ASSERT_LE(lines.size(), 11u);
  EXPECT_EQ(lines.front().rfind("eval: 57/576, 57 success, 0 errors", 0), 0u) << lines.front();
  EXPECT_EQ(lines.back().rfind("eval: 576/576, 576 success, 0 errors", 0), 0u) << lines.back();
}

TEST(ProgressTest, CountIncludesWorkAnEarlierRunFinished) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  Progress progress("demos", 2016, 2000, f, 0);
  progress.Update(16);
  progress.Finish();
  const auto lines = Lines(Contents(f));
  std::fclose(f);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("demos: 2016/2016", 0), 0u) << lines[0];
}

TEST(ProgressTest, FinishPrintsTheFinalCountEvenWhenNothingWasUpdated) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  Progress progress("expert", 10, 0, f, 0);
  progress.Finish();
  progress.Finish();  // idempotent
  const auto lines = Lines(Contents(f));
  std::fclose(f);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("expert: 0/10", 0), 0u) << lines[0];
}

TEST(ProgressTest, TerminalRedrawsOneLineAndMessagesGetLinesOfTheirOwn) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  Progress progress("demos", 4, 0, f, /*interactive=*/1);
  progress.Update(1);  // the first update is drawn
  progress.Message("demos: t start 0 did not succeed");
  progress.Update(4);  // the last one always is
  progress.Finish();
  const std::string text = Contents(f);
  std::fclose(f);
  // The redrawn line starts with a carriage return; the message ends it first.
  EXPECT_NE(text.find("\rdemos: [######..................] 1/4"), std::string::npos) << text;
  EXPECT_NE(text.find("\ndemos: t start 0 did not succeed\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\rdemos: [########################] 4/4"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace wiser::benchmark
