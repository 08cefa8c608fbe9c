#include "benchmark/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace wiser::benchmark {
namespace {

// What `use` made a Progress write: it gets a temporary FILE* to pass on.
std::string Capture(const std::function<void(std::FILE*)>& use) {
  std::FILE* f = std::tmpfile();
  if (f == nullptr) throw std::runtime_error("tmpfile failed");
  use(f);
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0) out.append(buffer, n);
  std::fclose(f);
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
  const std::string text = Capture([](std::FILE* f) {
    Progress progress("eval", 576, 0, f, /*interactive=*/0);
    for (size_t done = 1; done <= 576; ++done) {
      progress.Update(done, std::to_string(done) + " success, 0 errors");
    }
    progress.Finish();
  });
  EXPECT_EQ(text.find('\r'), std::string::npos);
  const auto lines = Lines(text);
  // A line each 57 episodes (a tenth), the last at 576/576, and no repeat at Finish.
  ASSERT_GE(lines.size(), 10u);
  ASSERT_LE(lines.size(), 11u);
  EXPECT_EQ(lines.front().rfind("eval: 57/576, 57 success, 0 errors", 0), 0u) << lines.front();
  EXPECT_EQ(lines.back().rfind("eval: 576/576, 576 success, 0 errors", 0), 0u) << lines.back();
}

TEST(ProgressTest, CountIncludesWorkAnEarlierRunFinished) {
  const auto lines = Lines(Capture([](std::FILE* f) {
    Progress progress("demos", 2016, 2000, f, 0);
    progress.Update(16);
    progress.Finish();
  }));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("demos: 2016/2016", 0), 0u) << lines[0];
}

TEST(ProgressTest, FinishPrintsTheFinalCountEvenWhenNothingWasUpdated) {
  const auto lines = Lines(Capture([](std::FILE* f) {
    Progress progress("expert", 10, 0, f, 0);
    progress.Finish();
    progress.Finish();  // idempotent
  }));
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].rfind("expert: 0/10", 0), 0u) << lines[0];
}

TEST(ProgressTest, TerminalRedrawsOneLineAndMessagesGetLinesOfTheirOwn) {
  const std::string text = Capture([](std::FILE* f) {
    Progress progress("demos", 4, 0, f, /*interactive=*/1);
    progress.Update(1);  // the first update is drawn
    progress.Message("demos: t start 0 did not succeed");
    progress.Update(4);  // the last one always is
    progress.Finish();
  });
  // The redrawn line starts with a carriage return; the message ends it first.
  EXPECT_NE(text.find("\rdemos: [######..................] 1/4"), std::string::npos) << text;
  EXPECT_NE(text.find("\ndemos: t start 0 did not succeed\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\rdemos: [########################] 4/4"), std::string::npos) << text;
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace wiser::benchmark
