#include "common/text.h"

#include <gtest/gtest.h>

namespace wiser::common {
namespace {

// The resume command a run prints must read back as the same words in a
// POSIX shell: plain words as they are, the rest in single quotes.
TEST(ShellQuotedTest, QuotesOnlyWhatTheShellWouldChange) {
  EXPECT_EQ(ShellQuoted({"wiser", "eval", "--run-dir", "runs/a-1", "--seed=3"}),
            "wiser eval --run-dir runs/a-1 --seed=3");
  EXPECT_EQ(ShellQuoted({"--filter", "^test/fruit/[0-2]$"}), "--filter '^test/fruit/[0-2]$'");
  EXPECT_EQ(ShellQuoted({"--label", "my policy"}), "--label 'my policy'");
  EXPECT_EQ(ShellQuoted({"it's"}), "'it'\\''s'");
  EXPECT_EQ(ShellQuoted({"a", ""}), "a ''");
  EXPECT_EQ(ShellQuoted({}), "");
}

}  // namespace
}  // namespace wiser::common
