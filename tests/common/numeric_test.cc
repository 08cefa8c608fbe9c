#include "common/numeric.h"

#include <gtest/gtest.h>

namespace wiser::common {
namespace {

TEST(MedianTest, OddEvenEmpty) {
  EXPECT_EQ(Median({3, 1, 2}), 2.0);
  EXPECT_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_EQ(Median({}), 0.0);
}

TEST(PercentileTest, NearestRankRoundingHalfUp) {
  const std::vector<double> v = {5, 1, 4, 2, 3};
  EXPECT_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_EQ(Percentile(v, 0.5), 3.0);
  EXPECT_EQ(Percentile(v, 1.0), 5.0);
  EXPECT_EQ(Percentile({1, 2, 3, 4}, 0.5), 3.0);  // index 1.5 rounds up
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(Percentile(hundred, 0.99), 99.0);  // index 98.51 -> 99th value
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
}

}  // namespace
}  // namespace wiser::common
